"""Issue 15, done-when 3: two hours of traffic at 120 vehicles/h through the whole graph, healthy
and with the pier scoured to 1 m after the baseline (``make test-traffic``, run by ``.ci/run``)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tests.support.graph import SCOURWATCH, domain, env
from tests.support.paths import ROOT

pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed for graph tests")
pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")

SCENARIOS = ROOT / "scenarios"
pytestmark = pytest.mark.traffic


def _run(tmp_path: Path, name: str) -> tuple[subprocess.CompletedProcess, list[dict]]:
    alerts = tmp_path / "alerts.json"
    cmd = [*SCOURWATCH, "run", "--scenario", str(SCENARIOS / f"{name}.yaml"), "--alerts-json",
           str(alerts), "--domain-id", domain(), "--log-dir", str(tmp_path / "logs")]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=3600, env=env())
    return r, json.loads(alerts.read_text()) if alerts.exists() else []


def _told(stdout: str) -> float:
    return float(stdout.split("stream told to ")[1].split(" s")[0])


def test_two_healthy_hours_of_traffic_raise_no_alert(tmp_path):
    r, alerts = _run(tmp_path, "traffic")
    assert r.returncode == 0, r.stdout + r.stderr
    assert _told(r.stdout) >= 7200 - 20, r.stdout
    assert alerts == [], alerts


def test_the_pier_scoured_to_1_m_in_the_stream_is_located_at_the_pier(tmp_path):
    """The scour comes at 30 min (after the 20-window baseline): no alert names another support than
    the pier (one may say its location is undetermined between candidates that hold the pier), none
    comes before the scour, the first naming the pier within a quarter of an hour of it, at the
    depth (1 m) within 0.5 m."""
    r, every = _run(tmp_path, "traffic_pier")
    assert r.returncode == 0, r.stdout + r.stderr
    assert every, r.stdout + (tmp_path / "logs" / "scour_locator.log").read_text()[-3000:]
    assert min(a["stamp"] for a in every) > 1800, every[0]
    for a in every:
        assert a["supports"] in (["pier"], []) and (
            a["supports"] or any("pier" in c for c in a["candidates"])
        ), a
    alerts = [a for a in every if a["supports"]]
    assert alerts, every
    first = min(a["stamp"] for a in alerts)  # the end of the window that raised it, s of the stream
    assert 1800 < first <= 1800 + 900, alerts[0]
    # Depth: the first alert's within 0.5 m, the median within 0.1 m, and ≥ 90 % of them within 0.5 m
    # (measured 2026-12-17 at persist 2: 88 alerts, median 0.99 m, 84 within 0.5 m; the others,
    # 0.26–0.46 m, are windows whose M6 barely moved — a local window is noisier than M1's 16 s).
    depths = np.array([a["depths_m"]["pier"] for a in sorted(alerts, key=lambda a: a["stamp"])])
    assert abs(depths[0] - 1.0) <= 0.5 and abs(np.median(depths) - 1.0) <= 0.1, depths
    assert np.mean(np.abs(depths - 1.0) <= 0.5) >= 0.9, depths
    for a in alerts:
        assert a["windows_per_hour"]["M1"] > 10 and a["windows_per_hour"]["M6"] > a["windows_per_hour"]["M1"]
