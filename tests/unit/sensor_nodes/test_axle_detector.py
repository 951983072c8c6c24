"""Issue 13: the deck-end axle detector (the documented alternative to dating departures from the
accelerometers) and the locator's rule for the sensors' own departures — without DDS."""

from pathlib import Path

import numpy as np
import pytest

from bridge_model.config import ConfigError
from locator_node.buffer import window_start
from msgs_schema.contract import AXLE_ENTRY, AXLE_EXIT
from scour_sim_node.config import PassSpec
from scour_sim_node.vbi import Pass
from scourwatch.graph.nodes import node_commands
from scourwatch.graph.scenario import Scenario
from sensor_nodes.axle import AxleCounter, AxleDetectorConfig, Crossing, axle_departure


def test_crossings_are_the_axles_over_the_deck_ends():
    """Entry at x = 0 and exit at x = L for both axles, against the pass's own times (independent:
    approach / v and (approach + L + wheelbase) / v)."""
    p = Pass(PassSpec(72.0, "A", 1))
    got = p.axle_crossings()
    assert [(e, a) for e, a, _ in got] == [(AXLE_ENTRY, 0), (AXLE_ENTRY, 1), (AXLE_EXIT, 0), (AXLE_EXIT, 1)]
    t = {(e, a): time for e, a, time in got}
    assert t[(AXLE_ENTRY, 0)] == pytest.approx(p.times["front_enters_s"], abs=1e-12)
    assert t[(AXLE_EXIT, 1)] == pytest.approx(p.departure_time, abs=1e-12)
    v = 72.0 / 3.6
    assert t[(AXLE_EXIT, 0)] - t[(AXLE_ENTRY, 0)] == pytest.approx(p.bridge_config.geometry.deck_length_m / v)


def test_departure_is_the_last_exit_with_the_set_timing_error():
    """Over 400 passes: the reported departure − the rear axle's exit has the mean latency and the
    σ jitter set (±10 %), and every one is within 0.3 s (issue 13's tolerance) at 2 ms jitter."""
    p = Pass(PassSpec(60.0, "B", 2))
    cfg = AxleDetectorConfig(jitter_s=0.004, latency_s=0.01)
    err = np.array([axle_departure(p.axle_crossings(), cfg, seed) - p.departure_time for seed in range(400)])
    assert err.mean() == pytest.approx(0.01, abs=0.1 * 0.004)
    assert err.std() == pytest.approx(0.004, rel=0.1)
    good = [
        axle_departure(p.axle_crossings(), AxleDetectorConfig(), s) - p.departure_time for s in range(400)
    ]
    assert max(abs(e) for e in good) < 0.3
    assert axle_departure(p.axle_crossings(), cfg, 7) == axle_departure(p.axle_crossings(), cfg, 7)  # seeded


def test_a_missed_exit_gives_no_departure_and_a_missed_entry_an_early_one():
    c = AxleCounter(AxleDetectorConfig(jitter_s=0.0), 0)
    events = [Crossing(AXLE_ENTRY, 0, 1.0), Crossing(AXLE_ENTRY, 1, 1.3), Crossing(AXLE_EXIT, 0, 4.0)]
    assert [c.feed(e) for e in events] == [None, None, None]  # one axle still on the deck
    assert c.feed(Crossing(AXLE_EXIT, 1, 4.3)) == 4.3
    # Every axle missed (miss_rate near 1): no departure, never a guess.
    assert (
        axle_departure(
            [(0, 0, 1.0), (0, 1, 1.3), (1, 0, 4.0), (1, 1, 4.3)], AxleDetectorConfig(miss_rate=0.999), 1
        )
        is None
    )


def test_window_start_leaves_out_a_far_sensors_lull():
    fs = 1000.0
    assert window_start([9330, 9400, 9450, 9480], fs) == 9425  # all agree: the median
    assert window_start([6400, 9400, 9450], fs) == 9425  # S1 quiet 3 s early: left out
    assert window_start([6400, 6500, 9400, 9450], fs) == 9425  # two lulls: both left out
    with pytest.raises(ValueError):
        window_start([], fs)


def test_scenario_axle_detector_starts_the_node_and_switches_the_locator(tmp_path: Path):
    base = {"passes": [{"speed_kmh": 50.0}], "noise_density_ug": 25.0}
    sc = Scenario.from_dict({**base, "axle_detector": {"jitter_s": 0.005}})
    assert sc.axle_detector == AxleDetectorConfig(jitter_s=0.005)
    cmds = dict(node_commands(tmp_path / "s.yaml", sc, None, None, {}))
    assert "jitter_s:=0.005" in cmds["scour_axle"]
    assert "departure_source:=axle" in cmds["scour_locator"] and "axle_strips:=True" in cmds["scour_sim"]
    off = dict(node_commands(tmp_path / "s.yaml", Scenario.from_dict(base), None, None, {}))
    assert "scour_axle" not in off and "departure_source:=axle" not in off["scour_locator"]
    assert Scenario.from_dict({**base, "axle_detector": {"enabled": False}}).axle_detector is None
    assert Scenario.from_dict(sc.to_dict()).axle_detector == sc.axle_detector  # round trip
    for bad, match in [
        ({"jitter": 0.1}, "axle_detector.jitter: unknown key"),
        ({"jitter_s": -1}, r"axle_detector.jitter_s = -1.0: must be in \[0, 1\] s"),
        ({"miss_rate": 1.0}, "axle_detector.miss_rate"),
        ("yes", "axle_detector: expected true or a mapping"),
    ]:
        with pytest.raises(ConfigError, match=match):
            Scenario.from_dict({**base, "axle_detector": bad})
