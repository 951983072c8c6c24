"""The ``--secure`` transport plan: one TCP connection per pair of participants, by construction."""

from __future__ import annotations

import json
import re

import pytest

from scourwatch.security.keys import KeyDir
from scourwatch.security.placement import (
    PORTS_PER_DOMAIN,
    Placement,
    base_port,
    joiner_env,
    transport_plan,
    write_profiles,
)

NODES = ["scour_record", "scour_sensor_S1", "scour_sensor_S2", "scour_locator", "scour_sim"]


@pytest.fixture(scope="module")
def keydir(tmp_path_factory):
    net = tmp_path_factory.mktemp("net")
    KeyDir(net).init()
    KeyDir(net).issue("hub")
    return net


def listed_ports(xml: str) -> set[int]:
    return {int(p) for p in re.findall(r"<physical_port>(\d+)</physical_port>", xml)}


def test_each_pair_is_connected_from_one_side_only(keydir, tmp_path):
    """Fast DDS 2.14: a participant connects to the peers it lists, and to a discovered peer
    whose port is above its own. Each pair must meet exactly one of the two rules: the later
    participant lists the earlier one and sits on a lower port, so the earlier never connects."""
    dom = 7
    plan = transport_plan(Placement(keydir), NODES, dom)
    write_profiles(Placement(keydir), plan, tmp_path)
    assert [s.participant_id for s in plan] == list(range(len(plan)))
    assert len({s.port for s in plan}) == len(plan)
    assert all(base_port(dom) <= s.port < base_port(dom + 1) for s in plan)
    for i, early in enumerate(plan):
        for late in plan[i + 1 :]:
            late_lists = early.port in listed_ports((tmp_path / f"{late.name}.xml").read_text())
            early_lists = late.port in listed_ports((tmp_path / f"{early.name}.xml").read_text())
            early_connects_on_discovery = late.port > early.port
            connections = late_lists + early_lists + early_connects_on_discovery
            assert connections == 1, (early.name, late.name, late_lists, early_lists)


def test_a_joiner_takes_the_port_below_the_plan_and_the_next_rank(keydir, tmp_path):
    dom = 7
    plan = transport_plan(Placement(keydir), NODES, dom)
    write_profiles(Placement(keydir), plan, tmp_path)
    env = joiner_env(keydir / "hosts" / "hub", tmp_path / "plan.json")
    xml = open(env["FASTRTPS_DEFAULT_PROFILES_FILE"]).read()
    port = int(re.search(r"<listening_ports><port>(\d+)</port>", xml).group(1))  # type: ignore[union-attr]
    assert port == min(s.port for s in plan) - 1  # below all: it connects, nobody connects to it
    assert f"<participantID>{len(plan)}</participantID>" in xml
    assert listed_ports(xml) == {s.port for s in plan}
    with pytest.raises(ValueError, match="takes a port in"):
        joiner_env(keydir / "hosts" / "hub", tmp_path / "plan.json", port=max(s.port for s in plan))
    assert len(json.loads((tmp_path / "plan.json").read_text())) == len(plan) < PORTS_PER_DOMAIN
