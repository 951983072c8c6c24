"""The Foxglove layout is generated from the locator's plan of the run's bridge: every panel reads
a topic that bridge's graph serves, M1 and each watched support's local mode at the sensor that
tracks it; the paper's is docs/foxglove_layout.json (drift: test_readme_tables)."""

import json
import re

import pytest

from bridge_model.bridge_file import load_bridge, sensor_names
from locator_node.bridge_plan import paper_plan, plan_for
from msgs_schema import contract
from scourwatch.cli import main
from scourwatch.cli.graph import write_live_layout
from scourwatch.graph.scenario import Scenario
from scourwatch.live.layout import SPECTRUM_TOPIC, foxglove_layout
from tests.support.paths import ROOT

THREE_SPAN = ROOT / "bridges" / "three_span_instrumented.yaml"


def _topics(layout: dict) -> list[str]:
    paths = re.findall(r'"(?:value|topicPath|topicToRender)": "(/[^"]*)"', json.dumps(layout))
    return [m.group(1) for p in paths if (m := re.match(r"(/[A-Za-z0-9_/]+?)(?:\.|$)", p))]


def _served(sensors: tuple[str, ...]) -> set[str]:
    served = {t.name for t in contract.all_topics(sensors) if t.recorded}
    return served | {SPECTRUM_TOPIC.format(sensor=s) for s in sensors}


@pytest.mark.parametrize("bridge", ["paper", "three_span"])
def test_every_panel_reads_a_topic_the_bridges_graph_serves(bridge):
    if bridge == "paper":
        plan, sensors = paper_plan(), contract.SENSORS
    else:
        plan, sensors = plan_for(load_bridge(THREE_SPAN)), sensor_names(THREE_SPAN)
    layout = foxglove_layout(plan)
    topics = _topics(layout)
    assert set(topics) <= _served(sensors), set(topics) - _served(sensors)
    for s in sensors:  # every sensor's block and spectrum shown
        assert f"/bridge/sensor/{s}" in topics and SPECTRUM_TOPIC.format(sensor=s) in topics


def test_the_three_span_shows_each_supports_local_mode_at_its_sensor():
    plan = plan_for(load_bridge(THREE_SPAN))
    shifts = foxglove_layout(plan)["configById"]["Plot!shifts"]
    labels = [p["label"] for p in shifts["paths"]]
    local = {t.support: f"{t.mode}@{t.sensor}" for t in plan.tracked if t.support is not None}
    assert labels[0].startswith("M1@") and labels[1:] == [local[s] for s in plan.supports if s in local]
    assert set(local) == set(plan.supports)  # the design put a sensor on every support


def test_a_live_run_leaves_its_bridges_layout_in_its_log_directory(tmp_path):
    scenario = Scenario.from_yaml(ROOT / "scenarios" / "three_span.yaml")
    line = write_live_layout(scenario, ("127.0.0.1", 8765), tmp_path)
    assert "ws://127.0.0.1:8765" in line and str(tmp_path / "foxglove_layout.json") in line
    written = json.loads((tmp_path / "foxglove_layout.json").read_text())
    assert written == foxglove_layout(plan_for(load_bridge(THREE_SPAN)))


def test_layout_of_a_bridge_without_sensors_is_one_line_and_exit_2(capsys):
    assert main(["layout", "--bridge", str(ROOT / "bridges" / "three_span.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "has no sensors" in err[0]
