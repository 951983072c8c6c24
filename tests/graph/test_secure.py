"""Issue 17 (part): the network's CA (``scourwatch keys``) and DDS over TLS between hosts.

The link tests run on loopback: every participant's only transport is TCP+TLS (or plain TCP for
the controls) bound to 127.0.0.1 with 127.0.0.1 peers (``tls_profile(interfaces=…)``), so nothing
leaves this host although the rmw is left at SYSTEM_DEFAULT (LOCALHOST would swap the profile's
transports for UDP and shared memory)."""

from __future__ import annotations

import datetime as dt
import json
import os
import socket
import stat
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from scourwatch.security.keys import KeyDir, KeysError, verify_peer
from scourwatch.security.tls_profile import tls_profile
from tests.support.graph import SCOURWATCH, domain
from tests.support.needs import require
from tests.support.paths import ROOT, SUPPORT

PEER = SUPPORT / "tls_peer.py"


def keys(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*SCOURWATCH, "keys", *args], capture_output=True, text=True, timeout=60)


def test_keys_init_issue_revoke_make_a_ca_host_keys_0600_and_a_crl(tmp_path):
    d = tmp_path / "net"
    r = keys("init", str(d))
    assert r.returncode == 0, r.stderr
    for host in ("hub", "s1", "s2"):
        r = keys("issue", str(d), host)
        assert r.returncode == 0 and host in r.stdout, r.stderr
        assert "PRIVATE KEY" not in r.stdout + r.stderr
    for key in [d / "ca" / "ca.key", *(d / "hosts").glob("*/host.key"), *(d / "hosts").glob("*/alert.key")]:
        assert stat.S_IMODE(key.stat().st_mode) == 0o600, key
    ca = (d / "ca" / "ca.pem").read_bytes()
    for host in ("hub", "s1", "s2"):
        assert (
            verify_peer(
                ca, (d / "ca" / "crl.pem").read_bytes(), (d / "hosts" / host / "host.pem").read_bytes()
            )
            is None
        )
    # one certificate in force per host; revocation is what frees the name
    r = keys("issue", str(d), "s1")
    assert r.returncode == 2 and "already has a certificate in force" in r.stderr
    r = keys("revoke", str(d), "s1")
    assert r.returncode == 0, r.stderr
    old = (d / "hosts" / "s1" / "host.pem").read_bytes()
    crl = (d / "hosts" / "hub" / "crl.pem").read_bytes()  # copied into every host directory
    assert crl == (d / "ca" / "crl.pem").read_bytes()
    assert verify_peer(ca, crl, old).startswith("revoked on")
    assert verify_peer(ca, crl, (d / "hosts" / "s2" / "host.pem").read_bytes()) is None
    from msgs_schema import signing

    signers = signing.load_trusted(d / "hosts" / "hub" / "alert_signers.json")
    assert set(signers) == {"hub", "s2"}  # the revoked host's alerts are trusted no more
    hub_key = signing.load_private(d / "hosts" / "hub" / "alert.key")
    assert signing.public_b64(signers["hub"]) == signing.public_b64(hub_key)
    assert keys("issue", str(d), "s1").returncode == 0  # re-issued: a new key, a new serial
    again = signing.load_trusted(d / "hosts" / "s2" / "alert_signers.json")
    assert set(again) == {"hub", "s1", "s2"}
    assert verify_peer(ca, crl, (d / "hosts" / "s1" / "host.pem").read_bytes()) is None
    listed = keys("list", str(d)).stdout
    assert listed.count("s1") == 2 and "revoked" in listed
    # clear errors, exit 2
    for args, text in (
        (("issue", str(tmp_path / "none"), "x"), "no CA here"),
        (("issue", str(d), "bad host"), "a DNS name"),
        (("issue", str(d), "s3", "--ip", "300.1.1.1"), "--ip"),
        (("revoke", str(d), "nobody"), "no certificate in force to revoke"),
        (("init", str(d)), "a CA already exists"),
    ):
        r = keys(*args)
        assert r.returncode == 2 and text in r.stderr, (args, r.stderr)


def test_verify_peer_refuses_another_ca_an_expired_certificate_and_a_forged_crl(tmp_path):
    good, other = KeyDir(tmp_path / "good"), KeyDir(tmp_path / "other")
    good.init()
    other.init("another CA")
    good.issue("s1")
    other.issue("s1")
    ca, crl = (good.ca_dir / "ca.pem").read_bytes(), (good.ca_dir / "crl.pem").read_bytes()
    mine = (good.host_dir("s1") / "host.pem").read_bytes()
    assert verify_peer(ca, crl, (other.host_dir("s1") / "host.pem").read_bytes()).startswith("not issued by")
    assert "outside its validity" in verify_peer(
        ca, crl, mine, at=dt.datetime.now(dt.UTC) + dt.timedelta(days=400)
    )
    assert verify_peer(ca, crl, (good.ca_dir / "ca.pem").read_bytes()) is not None  # a CA is no host
    forged = (other.ca_dir / "crl.pem").read_bytes()
    assert "not signed by the CA" in verify_peer(ca, forged, mine)
    with pytest.raises(KeysError, match="revoke"):
        good.issue("s1")


def test_the_profile_names_the_host_files_and_refuses_a_directory_without_them(tmp_path):
    k = KeyDir(tmp_path / "net")
    k.init()
    xml = tls_profile(
        k.issue("hub"),
        7411,
        [("127.0.0.1", 7410, 0)],
        interfaces=("127.0.0.1",),
        domain_id=3,
        participant_id=1,
    )
    import xml.etree.ElementTree as ET

    root = ET.fromstring(xml)
    ns = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    tls = root.find(".//f:tls", ns)
    assert tls is not None and tls.findtext("f:verify_file", namespaces=ns).endswith("hosts/hub/ca.pem")
    assert [v.text for v in tls.findall("f:verify_mode/f:verify", ns)] == [
        "VERIFY_PEER",
        "VERIFY_FAIL_IF_NO_PEER_CERT",
    ]
    assert root.findtext(".//f:useBuiltinTransports", namespaces=ns) == "false"
    # its id is fixed and its peer is reached at that peer's discovery port (7400 + 250·3 + 10 + 2·0)
    assert root.findtext(".//f:participantID", namespaces=ns) == "1"
    assert root.findtext(".//f:initialPeersList/f:locator/f:tcpv4/f:port", namespaces=ns) == "8160"
    with pytest.raises(FileNotFoundError, match=r"host\.key"):
        tls_profile(tmp_path, 7411)
    with pytest.raises(ValueError, match="1–65535"):
        tls_profile(k.host_dir("hub"), 70000)


# --- the link ---------------------------------------------------------------------------------

rclpy = pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed for the link tests")
pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")


def _free_ports(n: int) -> list[int]:
    """``n`` free ports, lowest first: a participant listed as a peer takes an earlier, lower port
    than those that list it, as in the graph's ``--secure`` plan (``placement.transport_plan``).
    Fast DDS 2.14 connects to the peers a participant lists, and to a discovered peer when that
    peer's port is above its own, so the port order decides who connects; drawn in random order,
    the pairs ran a configuration the product never does (CI: the plain-TCP control, its order
    not recorded, once received 0 of 169 samples)."""
    socks = [socket.socket() for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return sorted(ports)


def tls_profile_plain(port: int, peer: int | None, domain_id: int = 0, participant_id: int = 0) -> str:
    """A participant that speaks TCP without TLS (a host without any certificate): participant
    ``participant_id`` of ``domain_id``; its peer, if any, is participant 0 (see ``tls_profile``:
    a peer listed without its discovery port is tried at ids 0–3 only, and ids are drawn host-wide,
    so in a full test session the control pair once never met)."""
    from scourwatch.security.tls_profile import discovery_port

    peers = (
        f"<builtin><initialPeersList><locator><tcpv4><address>127.0.0.1</address>"
        f"<physical_port>{peer}</physical_port><port>{discovery_port(domain_id, 0)}</port>"
        "</tcpv4></locator></initialPeersList></builtin>"
        if peer
        else ""
    )
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors><transport_descriptor>
    <transport_id>plain</transport_id><type>TCPv4</type>
    <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
    <listening_ports><port>{port}</port></listening_ports>
  </transport_descriptor></transport_descriptors>
  <participant profile_name="plain" is_default_profile="true"><rtps>
    <participantID>{participant_id}</participantID>
    <userTransports><transport_id>plain</transport_id></userTransports>
    <useBuiltinTransports>false</useBuiltinTransports>
    {peers}
  </rtps></participant>
</profiles>
"""


class Capture:
    """Every TCP payload on loopback to or from ``ports`` (AF_PACKET: root only)."""

    def __init__(self, ports: set[int]) -> None:
        self.ports, self.payload, self.frames = ports, bytearray(), 0
        self.sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.ntohs(0x0003))
        self.sock.bind(("lo", 0))
        self.sock.settimeout(0.2)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self.stop.is_set():
            try:
                frame = self.sock.recv(262144)
            except TimeoutError:
                continue
            if len(frame) < 34 or frame[12:14] != b"\x08\x00" or frame[23] != 6:  # IPv4, TCP
                continue
            ihl = (frame[14] & 0x0F) * 4
            tcp = 14 + ihl
            sport, dport = struct.unpack("!HH", frame[tcp : tcp + 4])
            if sport in self.ports or dport in self.ports:
                self.frames += 1
                self.payload += frame[tcp + (frame[tcp + 12] >> 4) * 4 :]

    def close(self) -> bytes:
        self.stop.set()
        self.thread.join()
        self.sock.close()
        return bytes(self.payload)


def _participants(
    tmp_path: Path, specs: dict[str, tuple[str, str]], seconds: float, dom: str | None = None
) -> dict[str, dict]:
    """Start each (role, profile xml) participant, the publisher (the listener) first, on domain
    ``dom`` (the profiles' own, else a fresh one), and return their reports."""
    procs, dom = {}, dom or domain()
    for name, (role, xml) in sorted(specs.items(), key=lambda kv: kv[1][0] != "pub"):
        profile = tmp_path / f"{name}.xml"
        profile.write_text(xml)
        e = {**os.environ, "FASTRTPS_DEFAULT_PROFILES_FILE": str(profile), "ROS_DOMAIN_ID": dom,
             "ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT", "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
             "PYTHONPATH": str(ROOT)}  # fmt: skip
        e.pop("ROS_LOCALHOST_ONLY", None)
        t = seconds + (0.0 if role == "sub" else 2.0)
        log = (tmp_path / f"{name}.log").open("w")
        procs[name] = (subprocess.Popen([sys.executable, str(PEER), role, str(t)], stdout=subprocess.PIPE,
                                        stderr=log, text=True, env=e, cwd=ROOT), log)  # fmt: skip
        if role == "pub":
            time.sleep(2.0)  # the listener first (a client started earlier also connects, later)
    out = {}
    for name, (p, log) in procs.items():
        stdout, _ = p.communicate(timeout=seconds + 60)
        log.close()
        assert p.returncode == 0, (name, (tmp_path / f"{name}.log").read_text()[-2000:])
        # Fast DDS logs (a refused handshake) on stdout too, asynchronously: the report is the JSON line
        out[name] = json.loads([line for line in stdout.splitlines() if line.startswith('{"role"')][-1])
    return out


def test_tls_link_carries_the_sensor_topic_encrypted_and_admits_only_the_ca_s_hosts(tmp_path):
    """A hub publishing S1's raw blocks over TLS; a CA-signed host receives them; a host with another
    CA's certificate and one with no certificate (plain TCP) receive nothing; the loopback capture
    of the link holds none of the samples' bytes nor the topic's name — while the same capture of a
    plain-TCP pair (the control) holds both."""
    require(None if os.geteuid() == 0 else "the capture needs root (AF_PACKET)")
    good, other = KeyDir(tmp_path / "net"), KeyDir(tmp_path / "rogue")
    good.init()
    other.init("a rogue CA")
    hub_port, s1_port, rogue_port, plain_port, c_pub, c_sub = _free_ports(6)
    lo, dom = ("127.0.0.1",), domain()
    to_hub = [("127.0.0.1", hub_port, 0)]
    ids = {"domain_id": int(dom), "interfaces": lo}
    capture = Capture({hub_port, s1_port, rogue_port, plain_port})
    try:
        reports = _participants(tmp_path, {
            "hub": ("pub", tls_profile(good.issue("hub"), hub_port, participant_id=0, **ids)),
            "s1": ("sub", tls_profile(good.issue("s1"), s1_port, to_hub, participant_id=1, **ids)),
            "rogue_ca": ("sub", tls_profile(other.issue("s9"), rogue_port, to_hub, participant_id=2, **ids)),
            "no_cert": ("sub", tls_profile_plain(plain_port, hub_port, int(dom), 3)),
        }, seconds=15.0, dom=dom)  # fmt: skip
    finally:
        wire = capture.close()
    assert reports["hub"]["published"] > 50
    assert reports["s1"]["received"] >= 10, reports
    assert reports["rogue_ca"]["received"] == 0 and reports["no_cert"]["received"] == 0, reports
    marker = struct.pack("<d", 1234.5678)
    assert capture.frames > 50 and len(wire) > 20_000, (capture.frames, len(wire))
    assert wire.count(marker) == 0 and b"bridge/raw/S1" not in wire
    # the control: the same capture sees the samples of a plain-TCP pair in the clear
    capture, dom = Capture({c_pub, c_sub}), domain()
    try:
        control = _participants(tmp_path, {
            "c_pub": ("pub", tls_profile_plain(c_pub, None, int(dom), 0)),
            "c_sub": ("sub", tls_profile_plain(c_sub, c_pub, int(dom), 1)),
        }, seconds=15.0, dom=dom)  # fmt: skip
    finally:
        clear = capture.close()
    assert control["c_sub"]["received"] >= 5, control
    assert clear.count(marker) >= 250 * control["c_sub"]["received"] and b"bridge/raw/S1" in clear
