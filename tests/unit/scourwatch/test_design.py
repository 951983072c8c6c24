"""``scourwatch design``: one sensor per support at its local mode's anti-node plus the global one,
against the paper's own sensor plan, and the noise limit's scaling."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from bridge_model.bridge_file import load_bridge
from bridge_model.config import DEFAULT_SENSORS, BridgeConfig
from scourwatch.design.sensors import propose
from tests.support.paths import ROOT


def test_on_the_paper_s_bridge_it_proposes_the_paper_s_sensor_plan():
    """SPEC §2 put S1/S3 on the abutment columns 0.5 m up (M4, M5), S4 at the pier's base (M6)
    and S2 at deck level on the pier (M1): the design's anti-nodes land within one element."""
    design = propose(BridgeConfig(), 25.0, passes=3)
    got = {p.mode: (p.sensor.support, p.sensor.height_m) for p in design.placements}
    paper = {
        "M4": DEFAULT_SENSORS[0],
        "M1": DEFAULT_SENSORS[1],
        "M5": DEFAULT_SENSORS[2],
        "M6": DEFAULT_SENSORS[3],
    }
    assert got.keys() == paper.keys()
    for mode, spec in paper.items():
        support, height = got[mode]
        assert support == spec.support and abs(height - spec.height_m) <= 0.5 + 1e-9, (mode, got[mode])


def test_the_noise_limit_scales_with_the_noise_and_a_day_of_windows():
    """The Cramér–Rao σ_f is linear in the noise σ, and W independent windows divide it by √W."""
    a = propose(BridgeConfig(), 10.0, windows_per_day=100, passes=2)
    b = propose(BridgeConfig(), 40.0, windows_per_day=100, passes=2)
    for p, q in zip(a.placements, b.placements, strict=True):
        assert (p.sensor.support, p.sensor.height_m) == (q.sensor.support, q.sensor.height_m)
        assert q.min_depth_window_m == pytest.approx(4.0 * p.min_depth_window_m, rel=1e-9)
        assert p.min_depth_day_m == pytest.approx(p.min_depth_window_m / 10.0, rel=1e-12)
        assert p.slope_hz_per_m < 0 and math.isfinite(p.sigma_hz) and p.sigma_hz > 0


def test_on_the_three_span_bridge_one_sensor_per_support_and_the_global_one_written(tmp_path):
    out = tmp_path / "designed.yaml"
    r = subprocess.run([sys.executable, "-m", "scourwatch", "design", "--bridge", "bridges/three_span.yaml",
                        "--noise-density", "25", "--passes", "2", "--json", "--write", str(out)],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr
    sensors = json.loads(r.stdout)["sensors"]
    assert [s["mode"] for s in sensors] == ["west", "p1", "p2", "east", "M1"]
    assert [s["support"] for s in sensors[:4]] == ["west", "p1", "p2", "east"]
    written = load_bridge(out).bridge.sensors
    assert [(s.name, s.support, s.height_m) for s in written] == [
        (s["name"], s["support"], s["height_m"]) for s in sensors
    ]
    assert sensors[-1]["height_m"] == 9.0  # the global sway sensor at deck level
