"""Field data in, end to end: a recording made outside the project (the simulator's world, white
noise added and files written by numpy, obspy, pyuff and npTDMS) is imported, and ``scourwatch
locate`` on its bag — no simulator, no scenario — gives the alert ``scourwatch run`` gives on the
scenario that produced it: the pier, within 0.5 m of its 5 m; and so does the graph fed by the
example Imu driver. The CSV at 200 Hz runs in make test; every format at 1 kHz and 200 Hz, the Imu
path and a bad driver in make test-field."""

from __future__ import annotations

import json
import subprocess
import sys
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


IMU_DRIVER = Path(__file__).resolve().parents[2] / "examples" / "imu_driver.py"


def _imu_run(
    tmp_path: Path, bag: Path, driver_flags: list[str], quiet_s: float
) -> tuple[subprocess.CompletedProcess, str, list]:
    """The graph on an imu scenario, fed by examples/imu_driver.py replaying ``bag`` (reliable QoS
    both ways: nothing lost on the wire, so what the sensors name is the driver's doing)."""
    scenario = tmp_path / "imu.yaml"
    scenario.write_text(
        f"imu: {{rate_hz: 200, qos: reliable, end_after_quiet_s: {quiet_s:g}}}\nbaseline_windows: 3\n"
    )
    dom = domain()
    alerts_json = tmp_path / "imu_alerts.json"
    run = subprocess.Popen(
        [*SCOURWATCH, "run", "--scenario", str(scenario), "--alerts-json", str(alerts_json),
         "--log-dir", str(tmp_path / "imu_logs"), "--domain-id", dom],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env(),
    )  # fmt: skip
    driver_env = {**env(), "ROS_DOMAIN_ID": dom}
    try:
        driver = subprocess.run(
            [sys.executable, str(IMU_DRIVER), str(bag), "--qos", "reliable", *driver_flags],
            capture_output=True, text=True, timeout=900, env=driver_env,
        )  # fmt: skip
        out, err = run.communicate(timeout=300)
    finally:
        if run.poll() is None:
            run.kill()
    assert driver.returncode == 0, driver.stdout + driver.stderr
    done = subprocess.CompletedProcess(run.args, run.returncode, out, err)
    alerts = json.loads(alerts_json.read_text()) if alerts_json.exists() else []
    return done, driver.stderr, alerts


@pytest.mark.field
def test_an_imu_driven_graph_gives_the_same_alert(
    world: tuple, simulated_alerts: list[dict], tmp_path: Path
) -> None:
    """examples/imu_driver.py publishes the recording as sensor_msgs/Imu at 3× its rate (a 2-core
    machine keeps up with four sensor nodes there; at 8× samples were lost); the sensors read
    them (input:=imu) and the locator alerts as it did on the bag."""
    clean, starts, fs = world
    t, accel = simulate_recording(clean, fs, DENSITY_UG, 200.0, NOISE_SEED)
    bag = tmp_path / "bag"
    csv = write_csv(tmp_path / "rec.csv", t, accel, NAMES)
    imp = subprocess.run(
        [*SCOURWATCH, "import", "csv", str(csv), "--out", str(bag)],
        capture_output=True, text=True, timeout=300, env=env(),
    )  # fmt: skip
    assert imp.returncode == 0, imp.stderr
    r, _, alerts = _imu_run(tmp_path, bag, ["--speed", "3"], 8.0)
    assert r.returncode == 0, r.stdout + r.stderr
    assert alerts and all(_located(a) for a in alerts), (alerts, r.stdout)
    assert all(a["stamp"] > starts[FIRST_SCOURED] for a in alerts), alerts
    for s in NAMES:
        assert "imu:" not in (tmp_path / "imu_logs" / f"scour_sensor_{s}.log").read_text()  # nothing to name


@pytest.mark.field
def test_a_bad_driver_is_named_in_the_sensors_diagnostics_and_crashes_nothing(tmp_path: Path) -> None:
    """A driver whose clock runs 2 % fast, with one stamp 0.1 s back and one repeated: every sensor
    names each and keeps running; the run ends when the driver stops, saying that 30 s of quiet
    gave no window to decide on (exit 1, that one line: no node failed)."""
    rate = 200.0
    accel = 1e-4 * np.random.default_rng(2931).standard_normal((round(30 * rate), 4))
    path = write_csv(tmp_path / "quiet.csv", np.arange(accel.shape[0]) / rate, accel, NAMES)
    bag = tmp_path / "bag"
    imp = subprocess.run([*SCOURWATCH, "import", "csv", str(path), "--out", str(bag)],
                         capture_output=True, text=True, timeout=300, env=env())  # fmt: skip
    assert imp.returncode == 0, imp.stderr
    flags = ["--speed", "2", "--drift", "0.02", "--back-at", "5", "--repeat-at", "10"]
    r, _, alerts = _imu_run(tmp_path, bag, flags, 5.0)
    assert r.returncode == 1, r.stdout + r.stderr
    assert r.stderr.strip().splitlines() == [
        "scourwatch run: the drivers' data gave no usable free-vibration window: nothing was decided"
    ], r.stderr
    assert alerts == []
    for s in NAMES:
        log = (tmp_path / "imu_logs" / f"scour_sensor_{s}.log").read_text()
        assert "Traceback" not in log
        assert "+2.00 % off the nominal 200 Hz" in log, log[-2000:]
        assert "goes back" in log and "repeats: sample dropped" in log, log[-2000:]


def test_a_recording_with_no_usable_window_says_so(tmp_path: Path) -> None:
    """30 s of quiet: no vehicle, no free vibration. locate decides nothing and says why (exit 1)."""
    quiet = 1e-4 * np.random.default_rng(2932).standard_normal((6000, 4))
    path = write_csv(tmp_path / "quiet.csv", np.arange(6000) / 200.0, quiet, NAMES)
    bag = tmp_path / "bag"
    imp = subprocess.run([*SCOURWATCH, "import", "csv", str(path), "--out", str(bag)],
                         capture_output=True, text=True, timeout=300, env=env())  # fmt: skip
    assert imp.returncode == 0, imp.stderr
    r = subprocess.run(
        [*SCOURWATCH, "locate", str(bag), "--log-dir", str(tmp_path / "logs"), "--domain-id", domain()],
        capture_output=True, text=True, timeout=300, env=env(),
    )  # fmt: skip
    assert r.returncode == 1, r.stdout + r.stderr
    assert r.stderr.strip().splitlines()[-1] == (
        "scourwatch locate: the recording gave no usable free-vibration window: nothing was decided"
    )
