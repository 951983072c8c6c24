"""Issue 7 cores without DDS: every injected fault is what it says, and the locator's window checks
name each one (or repair it exactly) — never a crash, never a window that looks healthy."""

import json

import numpy as np
import pytest

from bridge_model.config import ConfigError
from locator_node.buffer import SensorBuffer, WindowError
from msgs_schema.params import ParamError, validate_params
from msgs_schema.samples import longest_run, sample_problem
from scourwatch.graph.scenario import Scenario
from sensor_nodes.faults import Fault, FaultPlan, OutBlock, parse_faults

FS = 1000.0
BLOCK = 250


def stream(plan: FaultPlan, x: np.ndarray, pass_id: int = 0) -> list[OutBlock]:
    out = []
    for k in range(0, x.size, BLOCK):
        y = plan.samples(pass_id, k, x[k : k + BLOCK])
        out += plan.wire(pass_id, OutBlock(k, y))
    return out


def buffer_of(blocks: list[OutBlock], t0: float = 100.0) -> SensorBuffer:
    b = SensorBuffer(FS)
    for o in blocks:
        b.add(o.first_index, o.samples, t0 + o.first_index / FS + o.stamp_offset_s)
    return b


@pytest.fixture
def signal() -> np.ndarray:
    t = np.arange(20_000) / FS
    rng = np.random.default_rng(1)
    return np.exp(-0.1 * t) * np.sin(2 * np.pi * 1.43 * t) + 0.01 * rng.normal(size=t.size)


def test_healthy_stream_is_clean(signal):
    b = buffer_of(stream(FaultPlan([], FS), signal))
    assert b.problems == [] and b.notes == []
    assert np.array_equal(b.window(0, signal.size), signal)


@pytest.mark.parametrize(
    "kind, match",
    [
        ("gap", "gap: sample 5000"),
        ("nan", "non-finite sample 5000"),
        ("stuck", "stuck channel: 1000 identical samples from sample 5000"),
        ("clip", "clipped at"),
    ],
)
def test_unrepairable_faults_make_the_window_unusable(signal, kind, match):
    plan = FaultPlan([Fault(kind, 0, at_s=5.0, duration_s=1.0)], FS)
    b = buffer_of(stream(plan, signal))
    with pytest.raises(WindowError, match=match):
        b.window(0, signal.size)
    # The window before the fault is untouched (a fault spoils only what it touches).
    if kind != "clip":  # clipping lowers the peak of the whole pass: the rest stays usable
        assert np.array_equal(b.window(0, 5000), signal[:5000])


def test_clock_jump_is_named_and_spoils_the_pass(signal):
    plan = FaultPlan([Fault("clock_jump", 0, at_s=8.0, value=0.25)], FS)
    b = buffer_of(stream(plan, signal))
    assert b.problems == ["clock jump of +0.250 s at sample 8000"]


def test_out_of_order_and_identical_duplicates_are_repaired_exactly(signal):
    plan = FaultPlan([Fault("out_of_order", 0, at_s=3.0), Fault("duplicate", 0, at_s=6.0)], FS)
    blocks = stream(plan, signal)
    order = [o.first_index for o in blocks]
    assert order[12:14] == [3250, 3000] and order.count(6000) == 2
    b = buffer_of(blocks)
    assert b.problems == []
    assert b.notes == [
        "out-of-order block at sample 3000 (placed by index)",
        "duplicate block at sample 6000 (identical, dropped)",
    ]
    assert np.array_equal(b.window(0, signal.size), signal)


def test_faults_only_touch_their_pass(signal):
    plan = FaultPlan([Fault("nan", 1, at_s=1.0)], FS)
    assert sample_problem(np.concatenate([o.samples for o in stream(plan, signal, pass_id=0)])) == ""


def test_crash_due_from_its_sample_on():
    plan = FaultPlan([Fault("crash", 2, at_s=4.0)], FS)
    assert not plan.crash_due(2, 3999) and plan.crash_due(2, 4000) and not plan.crash_due(1, 9000)


def test_sample_checks_do_not_flag_live_noise():
    """200 windows of white noise (float samples never repeat): no stuck, no clip, no false flag."""
    rng = np.random.default_rng(5)
    assert all(sample_problem(rng.normal(size=32_000)) == "" for _ in range(200))
    assert longest_run(np.array([1.0, 2, 2, 2, 3])) == (3, 1)


def test_fault_parsing_names_the_field():
    assert parse_faults("") == []
    assert parse_faults(json.dumps([{"kind": "gap", "pass_id": 1}])) == [Fault("gap", 1)]
    for bad, match in [
        ("[{", "not valid JSON"),
        ('{"kind": "gap"}', "JSON list"),
        ('[{"kind": "fire", "pass_id": 0}]', "fault kind 'fire'"),
        ('[{"kind": "gap", "pass_id": -1}]', "pass_id"),
        ('[{"kind": "gap", "pass_id": 0, "duration_s": 0}]', "duration_s"),
        ('[{"kind": "gap", "pass_id": 0, "when": 3}]', "unknown key 'when'"),
    ]:
        with pytest.raises(ValueError, match=match):
            parse_faults(bad)


BASE = {"passes": [{"speed_kmh": 30}, {"speed_kmh": 60}], "baseline_passes": 2}


@pytest.mark.parametrize(
    "patch, match",
    [
        ({"speed": 30}, "speed: unknown scenario key"),
        ({"passes": [{"speed_kmh": "fast"}]}, r"passes\[0\].speed_kmh"),
        ({"passes": [{"speed_kmh": -5}]}, r"passes\[0\]"),
        ({"passes": [{"road_class": "Z"}]}, r"passes\[0\]"),
        ({"passes": [{"scour": {"pier": 14.5}}]}, r"passes\[0\].*less than 14.5 m"),
        ({"snr": 0}, "snr.S1"),
        ({"dt": 0.5}, "dt"),
        ({"faults": [{"sensor": "S9", "kind": "gap"}]}, r"faults\[0\].sensor"),
        ({"faults": [{"sensor": "S1", "kind": "gap", "pass": 5}]}, r"faults\[0\].pass = 5"),
        ({"faults": [{"sensor": "S1", "kind": "boom"}]}, r"faults\[0\]: fault kind"),
    ],
)
def test_scenario_validation_names_the_field(patch, match):
    with pytest.raises(ConfigError, match=match):
        Scenario.from_dict({**BASE, **patch})


def test_scenario_faults_round_trip():
    sc = Scenario.from_dict({**BASE, "faults": [{"sensor": "S2", "kind": "stuck", "pass": 1, "at_s": 3}]})
    assert json.loads(sc.faults_json("S2")) == [{"kind": "stuck", "pass_id": 1, "at_s": 3}]
    assert Scenario.from_dict(sc.to_dict()).faults == sc.faults


@pytest.mark.parametrize(
    "doc, match",
    [
        ({"scour_locator": {"ros__parameters": {"persit": 2}}}, "scour_locator.persit: unknown parameter"),
        ({"scour_locator": {"ros__parameters": {"persist": "two"}}}, "persist = 'two': must be an integer"),
        ({"scour_locator": {"ros__parameters": {"persist": 0}}}, "persist = 0: must be ≥ 1"),
        ({"scour_locator": {"ros__parameters": {"method": "ssi"}}}, "choose one of pencil, fft"),
        ({"scour_sensor_S2": {"ros__parameters": {"snr": -1.0}}}, "scour_sensor_S2.snr = -1.0"),
        ({"scour_sim": {"ros__parameters": {"block_size": 0}}}, "block_size = 0"),
        ({"scour_simulator": {"ros__parameters": {}}}, "scour_simulator: unknown node"),
        ({"scour_sim": {"parameters": {}}}, "expected one key, ros__parameters"),
        ({"/**": {"ros__parameters": {"colour": 1}}}, "unknown parameter for every node"),
        ([1, 2], "expected a mapping"),
    ],
)
def test_params_validation_names_the_field(doc, match):
    with pytest.raises(ParamError, match=match):
        validate_params(doc)


def test_shipped_params_files_are_valid():
    import yaml

    for f in ("config/params.yaml", "bags/sample_params.yaml"):
        validate_params(yaml.safe_load(open(f)), f)
