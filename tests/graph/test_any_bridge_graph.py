"""The whole graph on a bridge of the owner's own (scenarios/three_span.yaml: the three-span
example with the five sensors `scourwatch design` proposed), as real processes over DDS."""

import pytest

from tests.support.graph import run
from tests.support.paths import ROOT

pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed for graph tests")
pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")


def test_a_three_span_bridge_through_the_graph_names_only_its_scoured_pier(tmp_path):
    """Its own sensors' topics (S1–S5) recorded; the ten baseline and two healthy passes raise
    nothing; the two passes with 2 m at pier 2 raise alerts that name no other support (a wrong
    support named is the worst failure), at least one of them located at p2 by the file's name."""
    from bridge_model.bridge_file import sensor_names
    from scourwatch.bag.rosbag2 import info

    scenario = ROOT / "scenarios" / "three_span.yaml"
    bag = tmp_path / "bag"
    r, alerts = run(tmp_path, str(scenario), "--bag", str(bag))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "14/14 passes processed" in r.stdout, r.stdout
    names = sensor_names(ROOT / "bridges" / "three_span_instrumented.yaml")
    assert names == ("S1", "S2", "S3", "S4", "S5")
    counts = {t.name: t.count for t in info(bag).topics}
    for s in names:
        assert counts.get(f"/bridge/sensor/{s}", 0) > 0 and counts.get(f"/bridge/raw/{s}", 0) > 0, s
    assert alerts is not None
    assert not [a for a in alerts if a["pass"] < 12], alerts  # healthy: nothing raised
    assert all(set(a["supports"]) <= {"p2"} for a in alerts), alerts
    located = [a for a in alerts if a["supports"] == ["p2"]]
    assert located and all(a["location"] == "p2" and a["depths_m"]["p2"] > 0 for a in located), alerts
