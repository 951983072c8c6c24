"""Typed configuration: YAML round trip, overrides, and errors that name the field."""

import pytest
import yaml

from bridge_model.config import BridgeConfig, ConfigError, ScourState
from bridge_model.fem.bridge import assemble
from bridge_model.fem.modes import summarise


def test_yaml_round_trip(tmp_path):
    cfg = BridgeConfig()
    path = tmp_path / "bridge.yaml"
    path.write_text(yaml.safe_dump(cfg.to_dict()))
    assert BridgeConfig.from_yaml(path) == cfg


def test_partial_override_keeps_other_defaults():
    cfg = BridgeConfig.from_dict({"sections": {"pier": {"EI": 2e10}}, "soil": {"k_subgrade": 2e7}})
    assert cfg.sections.pier.EI == 2e10
    assert cfg.sections.pier.rho_A == BridgeConfig().sections.pier.rho_A
    assert cfg.soil.k_subgrade == 2e7 and cfg.soil.gamma_eff == 9e3


def test_stiffer_soil_raises_m1():
    base = summarise(assemble(BridgeConfig())).frequencies_hz["M1"]
    stiff = summarise(assemble(BridgeConfig.from_dict({"soil": {"k_subgrade": 4e7}}))).frequencies_hz["M1"]
    assert stiff > base * 1.02


def test_a_number_yaml_reads_as_text_is_still_a_number(tmp_path):
    """PyYAML reads ``2.0e7`` (no exponent sign) as a string; a bridge file written so must work."""
    path = tmp_path / "bridge.yaml"
    path.write_text("soil:\n  k_subgrade: 2.0e7\n")
    assert BridgeConfig.from_yaml(path).soil.k_subgrade == 2.0e7


@pytest.mark.parametrize(
    "data,needle",
    [
        ({"sail": {}}, "sail: unknown key"),
        ({"soil": {"k": 1}}, "soil.k: unknown key"),
        ({"soil": {"k_subgrade": "stiff"}}, "soil.k_subgrade = 'stiff': must be a number"),
        ({"soil": {"delta_deg": 95}}, "soil.delta_deg = 95.0: must be between"),
        ({"sections": {"deck": {"EI": 0}}}, "sections.deck.EI = 0.0: must be positive"),
        ({"soil": 3}, "soil: expected a mapping"),
        ({"damping_ratio": 1.5}, "damping_ratio"),
        ({"geometry": {"span_m": 25.2}}, "geometry.span_m"),
    ],
)
def test_bad_config_is_named(data, needle):
    with pytest.raises(ConfigError, match=needle.replace("(", r"\(").replace(".", r"\.")):
        BridgeConfig.from_dict(data)


def test_scour_parse():
    assert ScourState.parse(["pier=2", "lhs=1.5"]) == ScourState(lhs=1.5, pier=2.0)
    assert ScourState.parse(["all=1"]) == ScourState(1.0, 1.0, 1.0)
    assert ScourState.parse(["ALL=1", "pier=0"]) == ScourState(1.0, 0.0, 1.0)
    with pytest.raises(ConfigError, match="unknown support"):
        ScourState.parse(["abutment=1"])
