"""Issue 7: the graph across hosts. Each sensor node on its own host (a network namespace), the sim,
locator, recorder and launcher on another, DDS over impaired links only (5 % loss, 50 ms delay,
each way; tests/support/netlab.py). `make test-net` runs these; they need root and /dev/net/tun and skip,
saying why, where they cannot run."""

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from scourwatch.security.keys import KeyDir
from scourwatch.security.tls_profile import tls_profile
from tests.support.graph import DATA, SCOURWATCH, domain, when_logged
from tests.support.needs import require
from tests.support.netlab import Lab, payload, socket_bytes, unavailable
from tests.support.paths import ROOT

pytestmark = pytest.mark.net
REASON = unavailable()


@pytest.fixture(autouse=True)
def _lab_possible() -> None:
    """Every test here needs the namespaces (under CI their absence fails: ``tests.support.needs``)."""
    require(REASON)


HOSTS = ["hub", "s1", "s2", "s3", "s4"]
UDP_PROFILE = ROOT / "scour_ros" / "fastdds_udp.xml"


def net_env() -> dict[str, str]:
    """DDS on the lab's subnet, UDP only (shared memory would bypass the links between namespaces)."""
    e = dict(os.environ)
    e.update(ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET", FASTRTPS_DEFAULT_PROFILES_FILE=str(UDP_PROFILE))
    e.pop("ROS_LOCALHOST_ONLY", None)
    return e


def run_multi_host(
    lab: Lab, tmp_path: Path, dom: str, *extra: str, env: dict[str, str] | None = None
) -> tuple[subprocess.CompletedProcess, list]:
    alerts = tmp_path / "alerts.json"
    cmd = [*lab.prefix("hub"), *SCOURWATCH, "run", "--scenario", str(DATA / "graph_net.yaml"),
           "--params", str(DATA / "params_net.yaml"), "--alerts-json", str(alerts), "--domain-id", dom,
           "--log-dir", str(tmp_path / "logs"), "--timeout", "400", *extra]  # fmt: skip
    for k in range(1, 5):
        cmd += ["--wrap", f"scour_sensor_S{k}={' '.join(lab.prefix(f's{k}'))}"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env or net_env())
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


def assert_same_alert(alerts: list, reference: list) -> None:
    """One alert, the single host's: same pass, support, sensors, and numbers to 1e-9 (the same
    samples reached the locator)."""
    assert len(alerts) == len(reference) == 1
    a, b = alerts[0], reference[0]
    assert (a["pass"], a["location"], a["supports"], a["sensors_used"]) == (
        b["pass"], b["location"], b["supports"], b["sensors_used"],
    )  # fmt: skip
    assert a["depths_m"]["pier"] == pytest.approx(b["depths_m"]["pier"], rel=1e-9)
    for m, v in b["shifts_percent"].items():
        assert a["shifts_percent"][m] == pytest.approx(v, rel=1e-9, abs=1e-12)


def test_lossy_delayed_links_give_the_single_host_alerts(tmp_path):
    reference = single_host(tmp_path / "single")
    assert [a["location"] for a in reference] == ["pier"]
    with Lab(HOSTS, loss=0.05, delay_s=0.05, seed=1, capture=True) as lab:
        r, alerts = run_multi_host(lab, tmp_path / "multi", domain())
        stats = dict(lab.stats)
        wire = payload(lab.captured, 17)
    assert r.returncode == 0, r.stdout + r.stderr
    assert stats["dropped"] > 100 and stats["forwarded"] > 5000, stats  # the links did carry it, lossily
    # The control of the TLS test's capture: plain DDS shows its topics on the link.
    assert b"rt/bridge/sensor/S1" in wire and b"rt/bridge/raw/S1" in wire
    # Reliable QoS repaired every loss: the same samples, so the same numbers.
    assert_same_alert(alerts, reference)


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


# --- issue 17: the same graph over TLS, and a rogue host ----------------------------------------


def _samples_in(bag: Path, topics: tuple[str, ...], n: int = 40) -> list[bytes]:
    """``n`` 24-byte runs of sample bytes (3 float64) from the middle of recorded CDR messages
    (only runs of 16 distinct bytes or more: a bridge at rest records zeros, which any stream has)."""
    from mcap.reader import make_reader

    chunks: list[bytes] = []
    with open(next(bag.glob("*.mcap")), "rb") as f:
        for _schema, _channel, message in make_reader(f).iter_messages(topics=list(topics)):
            mid = bytes(message.data[len(message.data) // 2 :][:24])
            if len(set(mid)) >= 16 and len(chunks) < n:  # a vibrating bridge's samples, not zeros
                chunks.append(mid)
    return chunks


def _start_rogues(lab: Lab, tmp_path: Path, dom: str, plan_file: Path, rogue_dir: Path) -> list:
    """Once the hub's TLS plan exists: a plain-UDP rogue and a TLS rogue with another CA's
    certificate that knows every participant's address and port, both on the rogue host."""
    deadline = time.monotonic() + 120
    while not plan_file.exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    plan = json.loads(plan_file.read_text())
    profile = tmp_path / "rogue_tls.xml"
    peers = [(s["address"], s["port"], s["participant_id"]) for s in plan]  # it knows every peer's id
    profile.write_text(
        tls_profile(
            rogue_dir, 21999, peers, interfaces=(lab.addr["rogue"],), domain_id=int(dom), participant_id=49
        )
    )
    procs = []
    for name, e in [
        ("udp", {**net_env(), "ROS_DOMAIN_ID": dom}),
        ("tls", {**os.environ, "ROS_DOMAIN_ID": dom, "ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT",
                 "FASTRTPS_DEFAULT_PROFILES_FILE": str(profile)}),
    ]:  # fmt: skip
        out = tmp_path / f"rogue_{name}.json"
        procs.append((name, out, subprocess.Popen(
            [*lab.prefix("rogue"), sys.executable, "-m", "tests.support.rogue_host", str(out), "300"],
            env=e, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT,
        )))  # fmt: skip
    return procs


def test_over_tls_the_hosts_give_the_single_host_alerts_and_a_rogue_host_gets_nothing_in(tmp_path):
    """Done-when 1 and 2. Every host of the lab has a certificate of the network's CA (with its
    address); the graph runs with --secure over TLS across the namespaces; on a sixth host, a
    rogue with the domain id listens and publishes fake alerts, once over plain UDP and once over
    TLS with another CA's certificate."""
    reference = single_host(tmp_path / "single")
    assert [a["location"] for a in reference] == ["pier"]
    hosts = [*HOSTS, "rogue"]
    dom = domain()
    with Lab(hosts, loss=0.01, delay_s=0.02, seed=3, capture=True) as lab:
        keys = KeyDir(tmp_path / "keys")
        keys.init()
        for h in HOSTS:
            keys.issue(h, (lab.addr[h],))
        other = KeyDir(tmp_path / "other")
        other.init("another CA")
        rogue_dir = other.issue("rogue", (lab.addr["rogue"],))
        multi, rogues = tmp_path / "multi", []
        starter = threading.Thread(
            target=lambda: rogues.extend(
                _start_rogues(lab, tmp_path, dom, multi / "logs" / "tls" / "plan.json", rogue_dir)
            ),
            daemon=True,
        )
        starter.start()
        on = [x for k in range(1, 5) for x in ("--on", f"scour_sensor_S{k}=s{k}")]
        e = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT"}
        r, alerts = run_multi_host(
            lab, multi, dom, "--secure", str(keys.root), *on, "--bag", str(multi / "bag"), env=e
        )
        starter.join(timeout=30)
        for _, _, p in rogues:
            p.terminate()
            p.wait(timeout=30)
        wire = payload(lab.captured, 6)
        rogue_ip = socket_bytes(lab.addr["rogue"])
        udp = payload([p for p in lab.captured if p[12:16] != rogue_ip], 17)
        knocks = sum(1 for p in lab.captured if p[9] == 6 and p[12:16] == rogue_ip)
        stats = dict(lab.stats)
    assert r.returncode == 0, r.stdout + r.stderr
    # 1. The same alerts as on one host, from the same samples.
    assert_same_alert(alerts, reference)
    # ... over TLS: the link carried megabytes of TLS records and not one byte of DDS in clear —
    # no topic name, no RTPS header, none of the recorded samples (raw ones cross it too).
    assert stats["forwarded"] > 5000 and len(wire) > 1_000_000, (stats, len(wire))
    assert wire.count(b"\x17\x03\x03") > 1000  # TLS 1.2+ application-data records
    for clear in (b"bridge/sensor", b"bridge/raw", b"scour/alerts", b"RTPS"):
        assert clear not in wire, clear
    samples = _samples_in(multi / "bag", ("/bridge/sensor/S1", "/bridge/raw/S1", "/bridge/sensor/S4"))
    assert len(samples) == 40 and not [c for c in samples if c in wire]
    assert b"RTPS" not in udp  # no DDS of ours over UDP at all (only the rogue sends any)
    # 2. The rogues: nothing in, nothing out.
    assert len(rogues) == 2
    for name, out, _ in rogues:
        got = json.loads(out.read_text())
        assert got["fakes_published"] > 10, (name, got)  # they were there, trying, all along
        assert got["sensor_messages"] == 0 and got["alerts_heard"] == 0, (name, got)
        assert got["fake_readers"] == 0, (name, got)
    assert knocks > 10  # the TLS rogue did connect to the participants' ports (its handshakes failed)
    assert "UNTRUSTED" not in r.stderr  # no fake even reached the launcher to be refused
    meta = (multi / "bag" / "metadata.yaml").read_text()
    assert "scourwatch.alerts_flagged: '0'" in meta and "scourwatch.alerts_trusted: '1'" in meta
