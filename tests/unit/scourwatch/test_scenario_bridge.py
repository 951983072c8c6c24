"""A scenario's ``bridge: FILE``: the bridge's own supports and sensors everywhere the launcher and
the simulator read a scenario, and one line naming the field for what does not fit."""

from pathlib import Path

import pytest

from bridge_model.config import ConfigError, SupportDepths
from scourwatch.graph.nodes import RunOptions, build_nodes
from scourwatch.graph.scenario import Scenario
from tests.support.paths import ROOT

BRIDGE = ROOT / "bridges" / "three_span_instrumented.yaml"


def _doc(**extra):
    return {"bridge": str(BRIDGE), "noise_density_ug": 1.0, "passes": [{"scour": {"p2": 1.5}}], **extra}


def test_the_bridge_files_sensors_and_supports_and_a_path_relative_to_the_scenario(tmp_path):
    folder = tmp_path / "s"
    folder.mkdir()
    (folder / "b.yaml").write_text(BRIDGE.read_text())
    s = Scenario.from_dict({**_doc(), "bridge": "b.yaml"}, folder)
    assert s.sensor_names == ("S1", "S2", "S3", "S4", "S5")
    assert s.bridge_file == str((folder / "b.yaml").resolve())
    assert s.passes[0].scour == SupportDepths({"p2": 1.5})
    assert s.to_dict()["bridge"] == s.bridge_file  # what the soak and the campaigns write back
    assert Scenario.from_dict({"passes": [{}]}).sensor_names == ("S1", "S2", "S3", "S4")  # the paper's


@pytest.mark.parametrize(
    ("patch", "message"),
    [
        (
            {"passes": [{"scour": {"pier": 1.0}}]},
            "passes[0].scour.pier: unknown support (the bridge's: west, p1",
        ),
        ({"passes": [{"scour": {"p2": 14.9}}]}, "scour p2 = 14.9 m"),
        ({"noise_density_ug": {"S1": 1.0}}, "noise_density_ug.S2: missing"),
        ({"faults": [{"sensor": "S6", "kind": "gap"}]}, "faults[0].sensor = 'S6': must be one of S1, S2"),
        ({"bridge": "nowhere.yaml"}, "nowhere.yaml: cannot read the bridge file"),
        ({"bridge": 3}, "bridge = 3: must be a bridge file's path"),
    ],
)
def test_what_does_not_fit_the_bridge_is_one_line_naming_it(patch, message):
    with pytest.raises(ConfigError) as err:
        Scenario.from_dict({**_doc(), **patch}, Path("."))
    assert message in str(err.value) and "\n" not in str(err.value)


def test_an_snr_needs_the_papers_reference_passes():
    doc = _doc()
    del doc["noise_density_ug"]
    with pytest.raises(ConfigError, match="noise_density_ug: a bridge file's sensors need a noise density"):
        Scenario.from_dict({**doc, "snr": 10}, Path("."))


def test_every_node_that_reads_the_sensors_is_told_the_bridge(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(
        (ROOT / "scenarios" / "three_span.yaml").read_text().replace("../bridges", str(ROOT / "bridges"))
    )
    scenario = Scenario.from_yaml(path)
    nodes = build_nodes(RunOptions(path, log_dir=tmp_path / "logs", bag=tmp_path / "bag"), scenario)
    told = {n.name for n in nodes if f"bridge_file:={scenario.bridge_file}" in n.cmd}
    assert {f"scour_sensor_S{k}" for k in range(1, 6)} | {"scour_locator", "scour_record"} <= told
    assert "scour_sim" not in told  # the simulator reads the bridge from the scenario itself
