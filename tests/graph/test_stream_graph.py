"""Issue 15 through the process graph: a traffic stream with no pass boundaries, the sensors' own
episodes, the locator's own windows, the truth only on /bridge/truth/vehicles."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from msgs_schema import contract
from tests.support.graph import DATA, run
from tests.support.paths import ROOT

pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed for graph tests")
pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")

SCENARIOS = ROOT / "scenarios"


def _read_bag(bag: Path) -> dict[str, list]:
    """Every message of the bag by topic, decoded by rosbags (the independent reader) with the
    definitions the bag carries."""
    from tests.support.bags import rosbags_messages

    out: dict[str, list] = {}
    for topic, msg in rosbags_messages(bag):
        out.setdefault(topic, []).append(msg)
    return out


def _stamp(h) -> float:
    return h.stamp.sec + h.stamp.nanosec * 1e-9


def test_a_stream_runs_through_the_graph_without_pass_boundaries(tmp_path):
    """graph_stream.yaml (5 minutes at 300 vehicles/h, 1 µg/√Hz): every block a sensor or the
    locator reads is of one stream (pass_id 0, sample indices contiguous); each vehicle's truth is
    on /bridge/truth/vehicles only; no window the locator used is one a vehicle entered (against
    that truth); cut windows are reported as such and never used; windows per hour per mode on
    /diagnostics; the bag read by rosbags to its end."""
    from scour_sim_node.traffic import vehicles
    from scourwatch.graph.scenario import Scenario

    bag = tmp_path / "bag"
    r, alerts = run(tmp_path, "graph_stream.yaml", "--bag", str(bag), timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "stream told to" in r.stdout and alerts == [], r.stdout
    scenario = Scenario.from_yaml(DATA / "graph_stream.yaml")
    fleet = vehicles(scenario.world.traffic)

    msgs = _read_bag(bag)
    for s in contract.SENSORS:
        for topic in (contract.raw(s).name, contract.sensor(s).name):
            blocks = msgs[topic]
            assert {b.pass_id for b in blocks} == {contract.STREAM_PASS_ID}, topic
            ends = [int(b.first_index) + len(b.accel) for b in blocks[:-1]]
            assert [int(b.first_index) for b in blocks[1:]] == ends, f"{topic}: not one contiguous stream"
        eps = msgs[contract.episodes(s).name]
        assert len(eps) == len(msgs[contract.sensor(s).name])  # one per block
        through = [int(e.through_index) for e in eps]
        assert through == sorted(through) and through[-1] > 0.9 * scenario.world.traffic.duration_s * 1000
    truth = msgs[contract.VEHICLE_TRUTH.name]
    assert len(truth) == len(fleet) >= 15
    got = sorted((round(float(t.front_enters_s), 6), t.header.frame_id) for t in truth)
    assert got == sorted((round(v.enters_s, 6), v.model.name) for v in fleet)
    assert all(t.rear_leaves_s > t.front_enters_s for t in truth)
    enters = [e for e, _ in got]

    # The departures that left the deck empty, from the sensors' own episodes as the bag holds
    # them, scored against the truth topic.
    from locator_node.occupancy import deck_events, score, windows
    from msgs_schema.records import Episode

    told = {}
    episodes = {}
    for s in contract.SENSORS:
        rows = msgs[contract.episodes(s).name]
        told[s] = int(rows[-1].through_index) / 1000.0
        episodes[s] = [
            Episode(int(a), int(b), int(c), float(h), float(t))
            for m in rows
            for a, b, c, h, t in zip(
                m.start_index, m.end_index, m.date_index, m.head_peak, m.tail_peak, strict=True
            )
        ]
    events = deck_events(episodes, 1000.0, "S1", "S3")
    truth_spans = [(float(t.front_enters_s), float(t.rear_leaves_s)) for t in truth]
    sc = score(events, windows(events, min(told.values())), truth_spans)
    assert sc.empty_departures >= 8 and sc.found >= sc.empty_departures - 1, sc
    assert max(abs(e) for e in sc.errors_s) <= 0.3 and sc.windows_entered == 0, sc

    modes = msgs[contract.MODES.name]
    used = [m for m in modes if m.window_ok]
    cut = [m for m in modes if "cut" in m.reason]
    assert len(used) >= 10 and cut, [m.reason for m in modes][:10]
    assert all(not m.window_ok and not m.estimates for m in cut)
    for m in used:
        inside = [t for t in enters if m.window_start_s < t < m.window_end_s]
        assert not inside, (
            f"window {m.pass_id} [{m.window_start_s:.2f}, {m.window_end_s:.2f}] s: entered at {inside}"
        )
    m1 = [m for m in used if m.window_end_s - m.window_start_s > 10]
    local = [m for m in used if m.window_end_s - m.window_start_s < 2]
    assert len(local) > len(m1) >= 3  # local modes are tracked far more often than M1

    status = [
        {kv.key: kv.value for kv in st.values}
        for d in msgs[contract.DIAGNOSTICS.name]
        for st in d.status
        if st.name == "scour_locator"
    ]
    last = status[-1]
    for mode in ("M1", "M4", "M5", "M6"):
        assert float(last[f"windows_per_hour_{mode}"]) > 0, last
    assert int(last["windows_used_M1"]) == sum(1 for m in m1)
    stats = json.loads((tmp_path / "stats" / "scour_sim.json").read_text())
    assert stats["published"][contract.VEHICLE_TRUTH.name] == len(fleet)
