"""Issue 17, defence in depth: alerts signed by the locator and verified by every reader (echo, the
recorder, the launcher), and sensor hosts checked by the locator against the CA and its CRL."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml

from msgs_schema import identity, signing
from msgs_schema.records import Alert
from scour_ros.runtime import seconds_to_stamp
from scourwatch.security.keys import KeyDir
from scourwatch.security.placement import Placement, node_params
from tests.support.graph import SCOURWATCH, domain, env, when_logged
from tests.support.paths import ROOT

SCENARIO, PARAMS = ROOT / "scenarios" / "default.yaml", ROOT / "config" / "params.yaml"
HOSTS = ["hub", "s1", "s2", "s3", "s4"]


def network(tmp_path: Path) -> KeyDir:
    keys = KeyDir(tmp_path / "keys")
    keys.init()
    for h in HOSTS:
        keys.issue(h)
    return keys


def identity_msg(host_dir: Path, sensor: str = "S3") -> SimpleNamespace:
    cert_pem, key = identity.load_host(str(host_dir))
    stamp = SimpleNamespace(sec=1_800_000_000, nanosec=5)
    msg = SimpleNamespace(
        header=SimpleNamespace(stamp=stamp), node=f"scour_sensor_{sensor}", sensor=sensor,
        certificate_pem=cert_pem, signature=b"",
    )  # fmt: skip
    msg.signature = identity.sign(msg, key)
    return msg


def test_a_host_identity_is_refused_once_revoked_forged_or_from_another_ca(tmp_path):
    keys = network(tmp_path)
    hub = keys.host_dir("hub")
    trust = identity.Trust(str(hub))
    msg = identity_msg(keys.host_dir("s3"))
    assert trust.check(msg) is None
    assert not trust.refresh()  # nothing changed
    # Another field under the same signature, or a signature by another host's key: refused.
    assert "bad signature" in trust.check(SimpleNamespace(**{**vars(msg), "sensor": "S1"}))
    other = identity_msg(keys.host_dir("s2"))
    assert "bad signature" in trust.check(SimpleNamespace(**{**vars(msg), "signature": other.signature}))
    rogue = KeyDir(tmp_path / "rogue")
    rogue.init("rogue CA")
    rogue.issue("s3")
    assert "not issued by" in trust.check(identity_msg(rogue.host_dir("s3")))
    # Revoked: the CRL in the hub's directory changes, the same Trust re-reads it.
    time.sleep(0.01)
    keys.revoke("s3")
    assert trust.refresh()
    assert "revoked on" in trust.check(msg)
    assert trust.check(identity_msg(keys.host_dir("s2"), "S2")) is None
    with pytest.raises(ValueError, match=r"ca\.pem"):
        identity.Trust(str(tmp_path / "nowhere"))


def test_each_node_gets_its_hosts_keys_and_a_bad_placement_is_refused(tmp_path, monkeypatch):
    monkeypatch.setenv("SCOURWATCH_KEYS", str(tmp_path / "local"))
    local = node_params("scour_locator", None)
    assert local["alert_signer"] == "local" and Path(local["alert_key"]).stat().st_mode & 0o777 == 0o600
    assert node_params("scour_sensor_S1", None) == {}
    keys = network(tmp_path)
    place = Placement(keys.root, "hub", {"scour_sensor_S3": "s3"})
    assert node_params("scour_sensor_S3", place) == {"host_dir": str(keys.host_dir("s3").resolve())}
    loc = node_params("scour_locator", place)
    assert loc["alert_signer"] == "hub" and loc["trust_dir"] == str(keys.host_dir("hub").resolve())
    assert node_params("scour_record", place)["alert_signers"].endswith("hub/alert_signers.json")
    nodes = ["scour_locator", "scour_sensor_S3"]
    place.check(nodes)
    with pytest.raises(ValueError, match="no node named scour_sensor_S9"):
        Placement(keys.root, "hub", {"scour_sensor_S9": "s1"}).check(nodes)
    with pytest.raises(ValueError, match="keys issue"):
        Placement(keys.root, "hub", {"scour_sensor_S3": "s7"}).check(nodes)
    with pytest.raises(ValueError, match="not a key directory"):
        Placement(tmp_path, "hub").check(nodes)


def test_echo_prints_an_unsigned_or_forged_alert_as_untrusted_never_as_scour():
    from scour_msgs.msg import ScourAlert

    from scourwatch.live.echo import alert_document
    from tests.support.forge_alert import fake

    key = signing.new_key()
    trusted = {"hub": key.public_key()}
    msg = fake(3).to_msg(ScourAlert, seconds_to_stamp(4.0))
    msg.signer, msg.signature = "hub", signing.sign(msg, key, "hub")
    text = alert_document(msg, trusted)
    assert text.startswith("# TRUSTED (signed by hub)")
    assert yaml.safe_load(text)["location"] == 2
    for bad, why in [("", "unsigned"), ("mallory", "not a trusted signer")]:
        m = fake(3).to_msg(ScourAlert, seconds_to_stamp(4.0))
        if bad:
            m.signer, m.signature = bad, signing.sign(m, signing.new_key(), bad)
        doc = yaml.safe_load(alert_document(m, trusted))
        assert doc["trust"].startswith("UNTRUSTED") and why in doc["trust"]
        assert "location" not in doc and doc["claimed"]["location"] == 2
    msg.depths_m = [0.5]  # a field changed after signing
    assert "bad signature" in yaml.safe_load(alert_document(msg, trusted))["trust"]


def test_a_forged_alert_on_the_locators_host_is_untrusted_in_echo_and_flagged_in_the_bag(tmp_path):
    """Done-when 3: a process on the locator's host (same domain, same transport, even the
    locator's node name) publishes an unsigned and a wrongly signed "scour at pier"; the real
    locator's alert is signed by this machine's local key. echo, the launcher and the bag tell
    them apart."""
    d, logs, bag = domain(), tmp_path / "logs", tmp_path / "bag"
    e = {**env(), "ROS_DOMAIN_ID": d}
    echo = subprocess.Popen(
        [*SCOURWATCH, "echo", "/scour/alerts", "--count", "3", "--timeout", "240", "--domain-id", d],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=e,
    )  # fmt: skip
    forged: dict[str, subprocess.CompletedProcess] = {}

    def forge() -> None:  # echo, the recorder and the launcher's monitor: 3 readers
        forged["r"] = subprocess.run(
            [sys.executable, "-m", "tests.support.forge_alert", "3", "local"],
            capture_output=True, text=True, timeout=120, env=e, cwd=ROOT,
        )  # fmt: skip

    thread = when_logged(logs / "scour_locator.log", "listening to", forge)
    alerts = tmp_path / "alerts.json"
    r = subprocess.run(
        [*SCOURWATCH, "run", "--scenario", str(SCENARIO), "--params", str(PARAMS), "--domain-id", d,
         "--log-dir", str(logs), "--bag", str(bag), "--alerts-json", str(alerts)],
        capture_output=True, text=True, timeout=400, env=e,
    )  # fmt: skip
    thread.join(timeout=120)
    try:
        out, err = echo.communicate(timeout=60)
    finally:
        echo.kill()
    assert r.returncode == 0, r.stdout + r.stderr
    f = forged["r"]
    assert f.returncode == 0 and json.loads(f.stdout)["matched"] == 3, f.stdout + f.stderr
    # The launcher: the genuine alert only; the two fakes said as untrusted.
    assert [(a["pass"], a["location"]) for a in json.loads(alerts.read_text())] == [(4, "pier")]
    assert r.stderr.count("UNTRUSTED alert ignored") == 2, r.stderr
    # echo: three documents, the locator's trusted, the fakes untrusted and without a location.
    assert echo.returncode == 0, err
    docs = [doc for doc in yaml.safe_load_all(out) if doc]
    assert len(docs) == 3, out
    real = [doc for doc in docs if "trust" not in doc]
    fakes = sorted((doc["claimed"]["pass_id"], doc["trust"]) for doc in docs if "trust" in doc)
    assert [x["pass_id"] for x in real] == [4] and real[0]["signer"] == "local"
    assert out.count("# TRUSTED (signed by local)") == 1
    assert fakes[0][0] == 901 and "unsigned" in fakes[0][1]
    assert fakes[1][0] == 902 and "bad signature for 'local'" in fakes[1][1]
    # The bag: three alerts recorded, the two fakes flagged in its metadata (rosbag2 custom_data).
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    custom = meta["custom_data"]
    assert (custom["scourwatch.alerts_trusted"], custom["scourwatch.alerts_flagged"]) == ("1", "2")
    flags = json.loads(custom["scourwatch.alerts_flags"])
    assert sorted(x["pass"] for x in flags) == [901, 902]
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert counts["/scour/alerts"] == 3
    info = subprocess.run([*SCOURWATCH, "bag", "info", str(bag)], capture_output=True, text=True, env=e)
    assert "1 trusted, 2 flagged" in info.stdout and info.stdout.count("UNTRUSTED /scour/alerts") == 2
    # The signature really covers the recorded alert: re-verified from the bag's own bytes.
    from tests.support.bags import rosbags_messages

    recorded = [m for t, m in rosbags_messages(bag) if t == "/scour/alerts"]
    local = signing.load_trusted(Path(os.environ["SCOURWATCH_KEYS"]) / "alert_signers.json")
    verdicts = sorted((int(m.pass_id), signing.check(m, local).trusted) for m in recorded)
    assert verdicts == [(4, True), (901, False), (902, False)]


def test_revoking_a_sensor_hosts_certificate_takes_it_offline_and_the_rest_decide(tmp_path):
    """Done-when 4: each sensor runs as its own host of the network; after pass 1, s3's
    certificate is revoked (the new CRL lands in the locator's host directory); the locator
    refuses S3 from then on and locates the pier's scour from S1, S2 and S4."""
    keys = network(tmp_path)
    logs, alerts, d = tmp_path / "logs", tmp_path / "alerts.json", domain()
    when_logged(logs / "scour_locator.log", "pass 1:", lambda: keys.revoke("s3"))
    echo: dict[str, subprocess.Popen] = {}

    def join() -> None:  # a user's echo joins the TLS run as a participant of the hub
        exports = subprocess.run(
            [*SCOURWATCH, "env", "--secure", str(keys.root), "--as", "hub", "--domain-id", d,
             "--plan", str(logs / "tls" / "plan.json")],
            capture_output=True, text=True, check=True, env=env(),
        ).stdout  # fmt: skip
        e = {**env(), **dict(line[len("export ") :].split("=", 1) for line in exports.splitlines()[1:])}
        echo["p"] = subprocess.Popen(
            [*SCOURWATCH, "echo", "/scour/alerts", "--count", "1", "--timeout", "200"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=e,
        )  # fmt: skip

    # The echo joins as soon as the run's plan is written (its closing bracket: complete), as a user
    # starting it beside the run would: at the locator's "listening to" (the cue before the managed
    # bring-up) it came up 12 s after, when the run had already ended (`scourwatch env` + echo's
    # imports took ~12 s on 2 cores while the graph started; the alert came 12 s after the cue).
    joiner = when_logged(logs / "tls" / "plan.json", "\n]", join)
    on = [x for k in range(1, 5) for x in ("--on", f"scour_sensor_S{k}=s{k}")]
    r = subprocess.run(
        [*SCOURWATCH, "run", "--scenario", str(SCENARIO), "--params", str(PARAMS), "--domain-id", d,
         "--log-dir", str(logs), "--alerts-json", str(alerts), "--secure", str(keys.root), *on],
        capture_output=True, text=True, timeout=400, env=env(),
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    joiner.join(timeout=60)
    assert "p" in echo, (logs / "scour_locator.log").read_text()
    out, err = echo["p"].communicate(timeout=230)
    assert echo["p"].returncode == 0, err
    assert (
        out.startswith("# TRUSTED (signed by hub)") and yaml.safe_load(out.split("---")[0])["location"] == 2
    )
    log = (logs / "scour_locator.log").read_text()
    assert "pass 0: learning baseline (window from sample" in log
    assert "at S1, S2, S3, S4;" in log.split("pass 1:")[1].split("\n")[0]  # S3 trusted before
    assert "S3 offline (untrusted: certificate of s3: revoked on" in log
    got = [Alert.from_json(a) for a in json.loads(alerts.read_text())]
    assert [(a.pass_id, a.location) for a in got] == [(4, "pier")]
    assert got[0].sensors_used == ["S1", "S2", "S4"]
    assert got[0].depths_m["pier"] == pytest.approx(5.0, abs=0.25)
    for k in (1, 2, 4):
        assert f"host s{k}: identity announced" in (logs / f"scour_sensor_S{k}.log").read_text()
