"""The locator on any bridge: the plan a bridge file gives it, and the inversion over N supports."""

from __future__ import annotations

import dataclasses

import pytest

from bridge_model.bridge_file import load_bridge
from bridge_model.config import BridgeConfig, SensorSpec
from bridge_model.fem.bridge import layout_of
from locator_node.bridge_plan import PLAN, paper_plan, plan_for
from locator_node.depth import Observation, ShiftModel, invert
from locator_node.locate import Locator, LocatorConfig
from tests.support.paths import ROOT

THREE_SPAN = ROOT / "bridges" / "three_span.yaml"


def three_span(sensors: tuple[SensorSpec, ...]) -> BridgeConfig:
    config = load_bridge(THREE_SPAN)
    return dataclasses.replace(config, bridge=dataclasses.replace(layout_of(config), sensors=sensors))


# One sensor per support at its pile head, and one at deck level on pier 1 (design's proposal).
SENSORS = (
    SensorSpec("S1", "west", 0.5),
    SensorSpec("S2", "p1", 0.0),
    SensorSpec("S3", "p2", 0.0),
    SensorSpec("S4", "east", 0.0),
    SensorSpec("S5", "p1", 9.0),
)


def test_the_paper_bridge_keeps_its_own_plan():
    plan = plan_for(load_bridge(ROOT / "bridges" / "paper.yaml"))
    assert plan.tracked == PLAN and plan.decision_modes == ("M1", "M4", "M5", "M6")
    assert plan.local_mode == {"lhs": "M4", "rhs": "M5", "pier": "M6"}
    assert plan.supports == paper_plan().supports == ("lhs", "pier", "rhs")


def test_another_bridge_watches_m1_everywhere_and_each_support_where_its_local_mode_moves():
    plan = plan_for(three_span(SENSORS))
    m1 = [t.sensor for t in plan.tracked if t.mode == "M1"]
    assert sorted(m1) == [s.name for s in SENSORS]
    local = {t.support: t for t in plan.tracked if t.support is not None}
    assert {s: t.sensor for s, t in local.items()} == {"west": "S1", "p1": "S2", "p2": "S3", "east": "S4"}
    assert plan.decision_modes == ("M1", "west", "p1", "p2", "east")
    ref = plan.reference_hz()
    decks = [t.mode for t in plan.tracked if t.mode.startswith("D")]
    assert decks, "the deck's bending modes beside the local ones are tracked"
    for support, t in local.items():
        for d in t.exclude:  # each left-out neighbour is a tracked mode, and never the mode itself
            assert d in ref and abs(ref[d] / ref[support] - 1.0) > 0.03
        near = [d for d in decks if 0.45 <= ref[d] / ref[support] <= 1.3]
        assert set(near) <= set(t.exclude)  # a deck mode in the band is left out


def test_a_bridge_without_sensors_is_refused_with_the_way_out():
    with pytest.raises(ValueError, match=r"no sensors.*scourwatch design"):
        plan_for(load_bridge(THREE_SPAN))


def test_the_inversion_names_one_of_four_supports_and_its_depth_from_the_models_own_shifts():
    """Shifts the model itself predicts for 1.5 m at pier 2 (plus an observation σ) are inverted
    back to pier 2 alone, at 1.5 m: the N-support search has nothing paper-shaped left in it."""
    model = ShiftModel(three_span(SENSORS))
    assert model.supports == ("west", "p1", "p2", "east")
    truth = model.shifts((0.0, 0.0, 1.5, 0.0))
    obs = {m: Observation(truth[m], 0.02) for m in ("M1", "west", "p1", "p2", "east")}
    inv = invert(model, obs, model_error=0.03, penalty=10.0)
    assert inv.supports == ["p2"]
    assert inv.depths_m["p2"] == pytest.approx(1.5, abs=0.05)


def test_alarm_modes_must_be_the_bridges_own():
    plan = plan_for(three_span(SENSORS))
    ref = plan.reference_hz()
    Locator(ref, LocatorConfig(alarm_modes=("M1", "p2")), bridge=plan)  # a support's local mode
    with pytest.raises(ValueError, match="choose among M1, west, p1, p2, east"):
        Locator(ref, LocatorConfig(alarm_modes=("M1", "p9")), bridge=plan)


def _ringing(f_hz: float, amplitudes: dict[str, float], fs: float = 1000.0, seconds: float = 20.0) -> dict:
    """Every sensor's free decay of one mode (2 % damping) at its own amplitude, in faint noise."""
    import numpy as np

    t = np.arange(round(seconds * fs)) / fs
    rng = np.random.default_rng(3)
    decay = np.exp(-0.02 * 2 * np.pi * f_hz * t) * np.sin(2 * np.pi * f_hz * t)
    return {s: a * decay + 1e-7 * rng.standard_normal(t.size) for s, a in amplitudes.items()}


def test_a_pole_with_another_supports_shape_is_not_taken_for_this_supports_mode():
    """One pole near pier 2's frequency, seen at every sensor in the east abutment's shape (as the
    three-span's sensors see each other's local modes): the east abutment's mode takes it, pier
    2's is not identified; rung in pier 2's own shape, pier 2's mode takes it."""
    plan = plan_for(three_span(SENSORS))
    ref = plan.reference_hz()
    loc = Locator(ref, LocatorConfig(), bridge=plan)
    f = 0.5 * (ref["p2"] + ref["east"])  # inside both modes' bands
    for owner, other in (("east", "p2"), ("p2", "east")):
        windows = _ringing(f, {s: 1e-3 * a for s, a in plan.shapes[owner].items()})
        found = {t.mode: e for t, e in zip(loc.plan, loc.identify_all(windows, 1000.0), strict=True)}
        assert found[owner] is not None and found[owner].valid, owner
        assert found[other] is None or not found[other].valid, (owner, other)


def test_a_local_mode_that_rose_is_set_aside_and_its_support_left_unseen():
    """Scour only lowers a frequency: a local mode read far above its baseline is another pole,
    and its support must not be taken for unscoured (on the three-span a risen pier-2 reading had
    1 m at pier 2 named at the west abutment, whose mode was not seen, by elimination)."""
    from locator_node.identify import ModalEstimate

    plan = plan_for(three_span(SENSORS))
    ref = plan.reference_hz()
    loc = Locator(ref, LocatorConfig(baseline_passes=4, update_model=False), bridge=plan)

    def window(scale: dict[str, float], k: int) -> list:
        jitter = 1.0 + 2e-4 * ((k * 7919 + 13) % 5 - 2)  # a healthy scatter of 0.02–0.04 %
        out = []
        for t in loc.plan:
            if t.mode == "west":
                out.append(None)  # the west abutment's mode not seen in this window
                continue
            f = ref[t.mode] * jitter * scale.get(t.mode, 1.0)
            out.append(ModalEstimate(f, 0.02, 0.9, "pencil", 1e-4 * f))
        return out

    for k in range(4):
        loc.decide(window({}, k))
    assert not loc.learning()
    result = loc.decide(window({"M1": 0.99, "p2": 1.01}, 1))  # M1 −1 %, pier 2's mode +1 %
    assert result.alarm and "p2@" in result.set_aside and "risen" in result.set_aside
    assert "west" not in result.supports  # not named by elimination
