"""Trucks in both directions: a right-to-left pass is the left-to-right pass of the bridge seen
from its other end, in the bridge's own frame (longitudinal motion and axle positions flipped)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yaml

from bridge_model.bridge_file import load_bridge
from bridge_model.config import ConfigError, SupportDepths
from bridge_model.fem.bridge import layout_of
from scour_sim_node.config import PassSpec, SimulationConfig, parse_pass
from scour_sim_node.vbi import Pass
from tests.support.paths import ROOT


def _symmetric_bridge(tmp_path):
    """The three-span example made symmetric end for end: both abutments the west one, both piers
    pier 2, sensors at mirrored places (S1 ↔ S4, S2 ↔ S3)."""
    raw = yaml.safe_load((ROOT / "bridges" / "three_span.yaml").read_text())
    west, _, p2, _ = raw["supports"]
    raw["spans_m"] = [20.0, 30.0, 20.0]
    raw["supports"] = [
        {**west, "name": "a"},
        {**p2, "name": "b"},
        {**p2, "name": "c"},
        {**west, "name": "d"},
    ]
    raw["sensors"] = [
        {"name": "S1", "support": "a", "height_m": 0.5},
        {"name": "S2", "support": "b", "height_m": 9.0},
        {"name": "S3", "support": "c", "height_m": 9.0},
        {"name": "S4", "support": "d", "height_m": 0.5},
    ]
    path = tmp_path / "symmetric.yaml"
    path.write_text(yaml.safe_dump(raw))
    return load_bridge(path)


def test_mirroring_twice_is_the_bridge_itself():
    layout = layout_of(load_bridge(ROOT / "bridges" / "three_span_instrumented.yaml"))
    once = layout.mirrored()
    assert once.names == tuple(reversed(layout.names))
    assert once.spans_m == tuple(reversed(layout.spans_m))
    assert once.mirrored() == layout


def test_a_symmetric_bridge_sees_a_reversed_pass_end_for_end(tmp_path):
    """Independent of how the mirror is built: on a bridge symmetric end for end, the reversed
    truck makes at S1 what the forward truck makes at S4, with the sign of x flipped (same road
    along the path, same scour at mirrored supports)."""
    config = _symmetric_bridge(tmp_path)
    sim = SimulationConfig(sensors=layout_of(config).sensors, free_vibration_s=2.0)
    length = layout_of(config).deck_length_m
    common = dict(speed_kmh=80.0, road_class="A", seed=3)
    forward = Pass(PassSpec(**common, scour=SupportDepths({"a": 1.5})), config, sim).run()
    back_spec = PassSpec(**common, scour=SupportDepths({"d": 1.5}), direction="right_to_left")
    back = Pass(back_spec, config, sim).run()
    scale = float(np.max(np.abs(forward.accel)))
    assert scale > 0
    for i, j in ((0, 3), (1, 2), (2, 1), (3, 0)):
        assert np.max(np.abs(back.accel[:, i] + forward.accel[:, j])) <= 1e-9 * scale
    assert np.allclose(back.axle_x, length - forward.axle_x, atol=1e-9)
    assert back.meta["direction"] == "right_to_left" and forward.meta["direction"] == "left_to_right"


def test_a_reversed_pass_is_another_pass():
    """Not a no-op: on the (unsymmetric) three-span bridge the two directions differ."""
    config = load_bridge(ROOT / "bridges" / "three_span_instrumented.yaml")
    sim = SimulationConfig(sensors=layout_of(config).sensors, free_vibration_s=1.0)
    one, other = (
        Pass(PassSpec(speed_kmh=90.0, seed=1, scour=SupportDepths({}), direction=d), config, sim).run().accel
        for d in ("left_to_right", "right_to_left")
    )
    assert np.max(np.abs(one - other)) > 0.1 * np.max(np.abs(one))


def test_a_bad_direction_is_one_line_naming_the_field():
    with pytest.raises(ConfigError, match=r"direction = 'north': choose left_to_right or right_to_left"):
        PassSpec(direction="north")
    with pytest.raises(ConfigError, match=r"passes\[2\]: direction = 'up'"):
        parse_pass({"speed_kmh": 40, "direction": "up"}, "passes[2]", 0)
    assert parse_pass({"direction": "right_to_left"}, "passes[0]", 0).direction == "right_to_left"
    assert dataclasses.replace(PassSpec()).direction == "left_to_right"
