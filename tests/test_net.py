"""Issue 7: the graph across hosts. Each sensor node on its own host (a network namespace), the sim,
locator, recorder and launcher on another, DDS over impaired links only (5 % loss, 50 ms delay,
each way; tests/netlab.py). `make test-net` runs these; they need root and /dev/net/tun and skip,
saying why, where they cannot run."""

import json
import os
import subprocess
from pathlib import Path

import pytest

from tests.netlab import Lab, unavailable
from tests.test_graph import DATA, SCOURWATCH, domain, when_logged

pytestmark = pytest.mark.net
REASON = unavailable()
HOSTS = ["hub", "s1", "s2", "s3", "s4"]
UDP_PROFILE = Path(__file__).parent.parent / "scour_ros" / "fastdds_udp.xml"


def net_env() -> dict[str, str]:
    """DDS on the lab's subnet, UDP only (shared memory would bypass the links between namespaces)."""
    e = dict(os.environ)
    e.update(ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET", FASTRTPS_DEFAULT_PROFILES_FILE=str(UDP_PROFILE))
    e.pop("ROS_LOCALHOST_ONLY", None)
    return e


def run_multi_host(lab: Lab, tmp_path: Path, dom: str) -> tuple[subprocess.CompletedProcess, list]:
    alerts = tmp_path / "alerts.json"
    cmd = [*lab.prefix("hub"), *SCOURWATCH, "run", "--scenario", str(DATA / "graph_net.yaml"),
           "--params", str(DATA / "params_net.yaml"), "--alerts-json", str(alerts), "--domain-id", dom,
           "--log-dir", str(tmp_path / "logs"), "--timeout", "400"]  # fmt: skip
    for k in range(1, 5):
        cmd += ["--wrap", f"scour_sensor_S{k}={' '.join(lab.prefix(f's{k}'))}"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=net_env())
    return r, (json.loads(alerts.read_text()) if alerts.exists() else [])


def single_host(tmp_path: Path) -> list:
    alerts = tmp_path / "alerts.json"
    r = subprocess.run(
        [*SCOURWATCH, "run", "--scenario", str(DATA / "graph_net.yaml"),
         "--params", str(DATA / "params_net.yaml"), "--alerts-json", str(alerts), "--domain-id", domain(),
         "--log-dir", str(tmp_path / "logs")],
        capture_output=True, text=True, timeout=600,
        env={**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"},
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    return json.loads(alerts.read_text())


@pytest.mark.skipif(REASON is not None, reason=REASON or "")
def test_lossy_delayed_links_give_the_single_host_alerts(tmp_path):
    reference = single_host(tmp_path / "single")
    assert [a["location"] for a in reference] == ["pier"]
    with Lab(HOSTS, loss=0.05, delay_s=0.05, seed=1) as lab:
        r, alerts = run_multi_host(lab, tmp_path / "multi", domain())
        stats = dict(lab.stats)
    assert r.returncode == 0, r.stdout + r.stderr
    assert stats["dropped"] > 100 and stats["forwarded"] > 5000, stats  # the links did carry it, lossily
    assert len(alerts) == len(reference) == 1
    a, b = alerts[0], reference[0]
    assert (a["pass"], a["location"], a["supports"], a["sensors_used"]) == (
        b["pass"], b["location"], b["supports"], b["sensors_used"],
    )  # fmt: skip
    # Reliable QoS repaired every loss: the same samples, so the same numbers.
    assert a["depths_m"]["pier"] == pytest.approx(b["depths_m"]["pier"], rel=1e-9)
    for m, v in b["shifts_percent"].items():
        assert a["shifts_percent"][m] == pytest.approx(v, rel=1e-9, abs=1e-12)


@pytest.mark.skipif(REASON is not None, reason=REASON or "")
def test_a_host_cut_off_mid_scenario_goes_offline_and_the_rest_still_locate(tmp_path):
    logs = tmp_path / "logs"
    with Lab(HOSTS, loss=0.05, delay_s=0.05, seed=2) as lab:
        when_logged(logs / "scour_sim.log", "pass 3:", lambda: lab.cut("s3"))
        r, alerts = run_multi_host(lab, tmp_path, domain())
        assert "s3" in lab.cut_hosts and lab.stats["cut"] > 0
    assert r.returncode == 0, r.stdout + r.stderr
    assert [(x["pass"], x["location"]) for x in alerts] == [(5, "pier")], alerts  # no false alarm
    assert "S3" not in alerts[0]["sensors_used"]
    assert alerts[0]["depths_m"]["pier"] == pytest.approx(5.0, abs=0.25)
    assert "S3 offline" in (logs / "scour_locator.log").read_text()
