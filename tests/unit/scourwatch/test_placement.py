"""The ``--secure`` transport plan without DDS: a renewed participant moves to a port no one has
used and lists every other participant; joiners keep to the ports the plan leaves free."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from scourwatch.security.placement import (
    Placement,
    base_port,
    free_port,
    joiner_env,
    read_plan,
    renew_profile,
    transport_plan,
    write_profiles,
)

NODES = ["scour_record", "scour_sim", "scour_sensor_S1", "scour_sensor_S2", "scour_locator"]
NS = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


@pytest.fixture(scope="module")
def keydir(tmp_path_factory):
    d = tmp_path_factory.mktemp("net")
    for cmd in (["init", str(d)], ["issue", str(d), "hub"]):
        subprocess.run([sys.executable, "-m", "scourwatch", "keys", *cmd], check=True, capture_output=True)
    return d


def peers_of(profile) -> list[int]:
    root = ET.parse(profile).getroot()
    return sorted(int(p.text) for p in root.iterfind(".//f:initialPeersList//f:physical_port", NS))


def test_a_renewed_participant_takes_the_highest_free_port_and_lists_all_others(keydir, tmp_path):
    placement, tls = Placement(keydir), tmp_path / "tls"
    plan = transport_plan(placement, NODES, domain_id=7)
    write_profiles(placement, plan, tls)
    base = base_port(7)
    assert [s.port for s in read_plan(tls / "plan.json")] == list(range(base, base + 6))
    renew_profile(placement, tls, "scour_sensor_S1")
    renew_profile(placement, tls, "scour_sensor_S1")  # a second renewal: again a port never used
    after = {s.name: s for s in read_plan(tls / "plan.json")}
    s1 = after["scour_sensor_S1"]
    assert s1.port == base + 48 and s1.participant_id == 48
    assert peers_of(tls / "scour_sensor_S1.xml") == sorted(s.port for n, s in after.items() if n != s1.name)
    assert peers_of(tls / "scour_sensor_S2.xml") == [base, base + 1, base + 2, base + 3]  # as written
    assert free_port(list(after.values())) == base + 6  # joiners: above the ranks, as before
    env = joiner_env(keydir / "hosts" / "hub", tls / "plan.json")
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"].endswith(f"join_{base + 6}.xml")
    with pytest.raises(ValueError, match="that no participant of the run uses"):
        joiner_env(keydir / "hosts" / "hub", tls / "plan.json", port=base + 48)


def test_a_plan_that_is_not_one_is_named(tmp_path):
    (tmp_path / "plan.json").write_text("[{}]")
    with pytest.raises(ValueError, match=r"plan\.json: not a run's plan\.json"):
        read_plan(tmp_path / "plan.json")
