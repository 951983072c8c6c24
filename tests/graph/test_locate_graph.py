"""Field data in, end to end: a recording made outside the project (the simulator's world, white
noise added and files written by numpy, obspy, pyuff and npTDMS) is imported, and ``scourwatch
locate`` on its bag — no simulator, no scenario — gives the alert ``scourwatch run`` gives on the
scenario that produced it: the pier, within 0.5 m of its 5 m. The CSV at 200 Hz runs in make test;
every format at 1 kHz and 200 Hz in make test-field."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tests.support.graph import DATA, SCOURWATCH, domain, env, run
from tests.support.recordings import (
    START,
    simulate_clean,
    simulate_recording,
    write_csv,
    write_mseed,
    write_tdms,
    write_uff,
)

pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed for graph tests")
pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")

SCENARIO = "recording_passes.yaml"
NOISE_SEED = 2930
DENSITY_UG = 1.0
NAMES = ["S1", "S2", "S3", "S4"]
TRUE_DEPTH_M = 5.0
WITHIN_M = 0.5
"""The issue's bound on the depth."""
FIRST_SCOURED = 4
"""Index of the first pass over the scoured pier."""


@pytest.fixture(scope="module")
def world() -> tuple[np.ndarray, list[float], float]:
    return simulate_clean(DATA / SCENARIO)


@pytest.fixture(scope="module")
def simulated_alerts(tmp_path_factory: pytest.TempPathFactory) -> list[dict]:
    """``scourwatch run`` on the scenario the recording is made of: the reference."""
    tmp = tmp_path_factory.mktemp("run")
    r, alerts = run(tmp, SCENARIO)
    assert r.returncode == 0, r.stdout + r.stderr
    assert alerts, r.stdout
    return alerts


def _write(fmt: str, folder: Path, rate: float, t: np.ndarray, accel: np.ndarray) -> tuple[Path, list[str]]:
    """The recording as its format's own library writes it, and the import's extra flags."""
    if fmt == "csv":
        return write_csv(folder / "rec.csv", t, accel, NAMES), []
    if fmt == "mseed":
        return write_mseed(folder / "rec.mseed", rate, accel, NAMES), ["--units", "m/s2"]
    if fmt == "uff":
        return write_uff(folder / "rec.uff", rate, accel, NAMES), []
    return write_tdms(folder / "rec.tdms", rate, accel, NAMES), []


def _located(alert: dict) -> bool:
    return alert["supports"] == ["pier"] and abs(alert["depths_m"]["pier"] - TRUE_DEPTH_M) <= WITHIN_M


CASES = [pytest.param("csv", 200.0, id="csv-200Hz")] + [
    pytest.param(fmt, rate, id=f"{fmt}-{rate:g}Hz", marks=pytest.mark.field)
    for fmt in ("csv", "mseed", "uff", "tdms")
    for rate in (1000.0, 200.0)
    if (fmt, rate) != ("csv", 200.0)
]


@pytest.mark.parametrize(("fmt", "rate"), CASES)
def test_locate_on_an_imported_recording_gives_the_simulated_runs_alert(
    fmt: str, rate: float, world: tuple, simulated_alerts: list[dict], tmp_path: Path
) -> None:
    clean, starts, fs = world
    t, accel = simulate_recording(clean, fs, DENSITY_UG, rate, NOISE_SEED)
    path, flags = _write(fmt, tmp_path, rate, t, accel)
    bag = tmp_path / "bag"
    imp = subprocess.run(
        [*SCOURWATCH, "import", fmt, str(path), "--out", str(bag), *flags],
        capture_output=True, text=True, timeout=300, env=env(),
    )  # fmt: skip
    assert imp.returncode == 0, imp.stdout + imp.stderr
    assert f"{rate:g} Hz" in imp.stdout and "no gaps" in imp.stdout, imp.stdout
    alerts_json = tmp_path / "alerts.json"
    r = subprocess.run(
        [*SCOURWATCH, "locate", str(bag), "--baseline-windows", "3", "--alerts-json", str(alerts_json),
         "--log-dir", str(tmp_path / "logs"), "--domain-id", domain()],
        capture_output=True, text=True, timeout=600, env=env(),
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    alerts = json.loads(alerts_json.read_text())
    assert simulated_alerts and all(_located(a) for a in simulated_alerts), simulated_alerts
    assert alerts, r.stdout
    assert all(_located(a) for a in alerts), alerts  # the same support, the depth within 0.5 m
    t0 = float(np.datetime64(START, "s").astype(int)) if fmt in ("mseed", "tdms") else 0.0
    assert all(a["stamp"] - t0 > starts[FIRST_SCOURED] for a in alerts), (alerts, starts)  # healthy: none
    # Recorded data is real: the sensors added nothing (their logs say so).
    assert "a recording (no noise added)" in (tmp_path / "logs" / "scour_sensor_S1.log").read_text()
