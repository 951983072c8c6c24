"""Issue 16: the committed sample bag cannot go stale, and the graph started by hand (the README's
quick start: `scourwatch run --print-commands`) gives the alert `scourwatch run` recorded in it.

One chain of equalities on the sample scenario: recorded by `make sample-bag` (`scourwatch run`)
== replayed through the graph from the bag's raw topics == started node by node from a shell.
"""

from __future__ import annotations

import json
import os
import shlex
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

from tests.support.domains import fresh_domain

pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed for graph tests")
pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")

from msgs_schema.records import Alert
from scourwatch.bag.rosbag2 import decoded
from tests.support.paths import ROOT

SAMPLE = ROOT / "bags" / "sample"
SCENARIO = ROOT / "bags" / "sample_scenario.yaml"
PARAMS = ROOT / "bags" / "sample_params.yaml"
SCOURWATCH = [sys.executable, "-m", "scourwatch"]


def domain() -> str:
    return fresh_domain()


def recorded_alerts() -> list[Alert]:
    return [Alert.from_msg(m) for _, m in decoded(SAMPLE, ["/scour/alerts"])]


def same_alerts(got: list[Alert], want: list[Alert], fresh: bool = False) -> None:
    """The same alerts: a replay of the same samples gives the same shifts to 1e-9. A graph that
    simulates them afresh (``fresh``) gives them to 1e-4 percentage points (its frequencies to
    1e-6): the sample bag was made on another BLAS build, and the simulated bridge's modes move by
    ~1e-7 between builds (scipy 1.17.1 / numpy 2.4.6: M1's shift −20.6419088 % against the bag's
    −20.6419063 % in CI, another mode's −0.4770656 % against −0.4770449 % here)."""
    assert [(a.pass_id, a.location, a.supports) for a in got] == [
        (a.pass_id, a.location, a.supports) for a in want
    ]
    for x, y in zip(got, want, strict=True):
        assert x.sensors_used == y.sensors_used
        assert (x.runner_up, x.candidates) == (y.runner_up, y.candidates)
        # The same windows give the same decision to 1e-9 (restored: it had been widened to 1e-6
        # for a ninth-digit difference between runs); a fresh simulation carries the BLAS build's
        # ~1e-7 in the modes into the inversion.
        tol = 1e-6 if fresh else 1e-9
        assert x.confidence == pytest.approx(y.confidence, abs=tol)
        for s, d in y.depths_m.items():
            assert x.depths_m[s] == pytest.approx(d, rel=tol)
        for mode, v in y.shifts_percent.items():
            assert x.shifts_percent[mode] == pytest.approx(
                v, rel=0 if fresh else 1e-9, abs=1e-4 if fresh else 1e-12
            )


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _foxglove_client(port: int, got: dict, deadline_s: float = 240.0) -> None:
    """Connect (retrying until the server is up), note the advertised topics, subscribe to the
    alerts, keep the first message's CDR payload."""
    from websockets.sync.client import connect

    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        try:
            ws = connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1", "foxglove.websocket.v1"])
            break
        except Exception as exc:  # not up yet (refused), or up but not yet answering the handshake
            got["connect_error"] = repr(exc)
            time.sleep(0.2)
    else:
        return
    got["connected_at"] = time.monotonic()
    with ws:
        channels: dict[int, str] = {}
        while time.monotonic() < end:
            try:
                m = ws.recv(timeout=1.0)
            except TimeoutError:
                continue
            except Exception as exc:  # the server went away (the run ended) before an alert came
                got["recv_error"] = repr(exc)
                return
            if isinstance(m, str):
                d = json.loads(m)
                if d.get("op") == "advertise":
                    fresh = {c["id"]: c["topic"] for c in d["channels"]}
                    channels.update(fresh)
                    got["advertised"] = sorted(channels.values())
                    for cid, topic in fresh.items():
                        if topic == "/scour/alerts":
                            ws.send(
                                json.dumps(
                                    {"op": "subscribe", "subscriptions": [{"id": 1, "channelId": cid}]}
                                )
                            )
            elif m[0] == 1:  # message data: opcode, subscription id (u32), log time (u64), payload
                sub, _ = struct.unpack_from("<IQ", m, 1)
                if sub == 1:
                    got["alert_cdr"] = bytes(m[13:])
                    return


def _replay_sample(tmp_path: Path, rate: str, *extra: str) -> list[Alert]:
    out = tmp_path / "replayed.json"
    cmd = [*SCOURWATCH, "run", "--scenario", str(SCENARIO), "--params", str(PARAMS), "--replay", str(SAMPLE),
           "--rate", rate, "--alerts-json", str(out), "--domain-id", domain(), "--timeout", "180",
           "--log-dir", str(tmp_path / "logs"), "--stats-dir", str(tmp_path / "stats"), *extra]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr + _node_logs(tmp_path)
    return [Alert.from_json(a) for a in json.loads(out.read_text())]


def same_replayed_alerts(tmp_path: Path, got: list[Alert], want: list[Alert]) -> None:
    """``same_alerts``, with the nodes' last log lines when not (what the locator decided)."""
    try:
        same_alerts(got, want)
    except AssertionError as exc:
        raise AssertionError(str(exc) + _node_logs(tmp_path)) from None


def _node_logs(tmp_path: Path) -> str:
    """Every node's last log lines and message counts (what to read when a replay went wrong)."""
    tails = [
        f"--- {log.name}\n" + "\n".join(log.read_text().splitlines()[-6:])
        for log in sorted((tmp_path / "logs").glob("*.log"))
    ]
    stats = [f"--- {p.name}: {p.read_text()[:600]}" for p in sorted((tmp_path / "stats").glob("*.json"))]
    return "\n" + "\n".join([*tails, *stats])


def test_the_committed_sample_bag_replays_to_the_alert_recorded_in_it(tmp_path):
    want = recorded_alerts()
    assert want, "the sample bag records no alert (make sample-bag)"
    assert want[-1].supports == ["pier"]  # the sample scenario scours the pier by 5 m
    # Once, no retry. This replay failed in 2 fresh-clone CI suites of about 8: S4's sensor node
    # read all 192 raw blocks and published none. A sensor holds its output until its readers have
    # matched, and released it only when its next block came: a short replay's last block arrived
    # before the match, and nothing released it again (now a timer does, sensor_nodes.node).
    same_replayed_alerts(tmp_path, _replay_sample(tmp_path, "10"), want)


def test_foxglove_sees_every_topic_and_receives_the_alert_live(tmp_path):
    """During a replay of the sample (at twice its pace), a Foxglove WebSocket client connected to
    `--foxglove` sees every recorded topic of the contract (and the live spectra) advertised and
    receives the alert (CDR, decoded here as scour_msgs/ScourAlert)."""
    from rclpy.serialization import deserialize_message
    from scour_msgs.msg import ScourAlert

    from msgs_schema import contract

    want = recorded_alerts()
    port = _free_port()
    got: dict = {}
    client = threading.Thread(target=_foxglove_client, args=(port, got), daemon=True)
    client.start()
    # Once, no retry (this run's locator once logged nothing while the sensors had readers: the
    # sensors' held output, released only by a next block, sensor_nodes.node).
    same_replayed_alerts(tmp_path, _replay_sample(tmp_path, "2", "--foxglove", f"127.0.0.1:{port}"), want)
    client.join(timeout=30)
    spectra = [f"/foxglove/spectrum/{s}" for s in contract.SENSORS]
    assert got.get("advertised") == sorted([t.name for t in contract.all_topics() if t.recorded] + spectra), (
        got
    )
    assert "alert_cdr" in got, {k: v for k, v in got.items() if k != "advertised"}
    same_alerts([Alert.from_msg(deserialize_message(got["alert_cdr"], ScourAlert))], want[:1])
    # The run left its bridge's layout (the paper's) beside its logs: the committed one.
    layout = tmp_path / "logs" / "foxglove_layout.json"
    assert layout.read_text() == (Path(__file__).parents[2] / "docs" / "foxglove_layout.json").read_text()


def test_the_graph_started_by_hand_gives_the_alert_scourwatch_run_recorded(tmp_path):
    d = domain()
    script = subprocess.run(
        [*SCOURWATCH, "run", "--scenario", str(SCENARIO), "--params", str(PARAMS), "--domain-id", d,
         "--log-dir", str(tmp_path / "logs"), "--print-commands"],
        capture_output=True, text=True, timeout=120, check=True,
    ).stdout  # fmt: skip
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    procs: dict[str, subprocess.Popen] = {}
    name = ""
    for line in script.splitlines():
        if line.startswith("export "):
            key, _, value = line[len("export ") :].partition("=")
            env[key] = shlex.split(value)[0] if value else ""
        elif line.startswith("# "):
            name = line[2:].strip()
        elif line.startswith(("trap ", "wait")):
            break  # the script's ending: wait for the simulator, linger, stop every node
        elif line.strip():
            assert line.endswith(" &")
            log = (tmp_path / f"{name}.log").open("w")
            argv = shlex.split(line[:-2])
            procs[name] = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=env)
    assert set(procs) == {"scour_sensor_S1", "scour_sensor_S2", "scour_sensor_S3", "scour_sensor_S4",
                          "scour_locator", "scour_sim"}  # fmt: skip
    assert list(procs)[-1] == "scour_sim"  # producers last
    try:
        assert procs["scour_sim"].wait(timeout=240) == 0, (tmp_path / "scour_sim.log").read_text()
        want = recorded_alerts()
        echo = subprocess.run(
            [*SCOURWATCH, "echo", "/scour/alerts", "--count", str(len(want)), "--timeout", "120",
             "--domain-id", d],
            capture_output=True, text=True, timeout=200, env=env,
        )  # fmt: skip
        assert echo.returncode == 0, echo.stderr + (tmp_path / "scour_locator.log").read_text()
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        deadline = time.monotonic() + 30
        for p in procs.values():
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
    docs = [doc for doc in yaml.safe_load_all(echo.stdout) if doc]

    class Msg:  # the echoed YAML read back as the message's attributes
        def __init__(self, d: dict) -> None:
            for k, v in d.items():
                setattr(self, k, Msg(v) if isinstance(v, dict) else v)

    same_alerts([Alert.from_msg(Msg(doc)) for doc in docs], want, fresh=True)
