"""Managed nodes: a sensor node started unconfigured (``autostart:=false``) is driven by hand over
its standard ``lifecycle_msgs`` services, as the README shows from Python: configured and active
it passes a recording's samples; deactivated it publishes nothing; activated again it sends what it
held, and resumes, with no sample lost or duplicated; the shutdown transition ends it cleanly."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tests.support.domains import fresh_domain

pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed for graph tests")
pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")

RATE = 200.0
BLOCK = 50


def _spin_until(node, done, timeout_s: float = 20.0) -> bool:
    import rclpy

    deadline = time.monotonic() + timeout_s
    while not done():
        if time.monotonic() > deadline:
            return False
        rclpy.spin_once(node, timeout_sec=0.05)
    return True


def test_a_sensor_driven_by_hand_through_its_life_cycle_loses_and_repeats_nothing(tmp_path: Path) -> None:
    import rclpy
    from lifecycle_msgs.msg import State, Transition
    from lifecycle_msgs.srv import ChangeState, GetState
    from scour_msgs.msg import AccelBlock

    from msgs_schema import contract
    from scour_ros.runtime import qos_profile, seconds_to_stamp

    domain = fresh_domain()
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": domain}
    sensor = Path(sys.executable).parent / "scour-sensor"
    log = open(tmp_path / "sensor.log", "w")
    proc = subprocess.Popen(
        [str(sensor), "--ros-args", "-r", "__node:=scour_sensor_S1", "-p", "sensor_id:=S1",
         "-p", "input:=recorded", "-p", f"sample_rate_hz:={RATE}", "-p", "stream:=true",
         "-p", "autostart:=false"],
        stdout=log, stderr=subprocess.STDOUT, env=env,
    )  # fmt: skip
    os.environ.update({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": domain})
    rclpy.init()
    node = rclpy.create_node("by_hand")
    try:
        got: list = []
        raw = contract.raw("S1")
        out = contract.sensor("S1")
        pub = node.create_publisher(AccelBlock, raw.name, qos_profile(raw.qos))
        node.create_subscription(AccelBlock, out.name, got.append, qos_profile(out.qos))
        change = node.create_client(ChangeState, "/scour_sensor_S1/change_state")
        get = node.create_client(GetState, "/scour_sensor_S1/get_state")

        def state() -> int:
            f = get.call_async(GetState.Request())
            assert _spin_until(node, f.done)
            return f.result().current_state.id

        def transition(t: int) -> None:
            req = ChangeState.Request()
            req.transition.id = t
            f = change.call_async(req)
            assert _spin_until(node, f.done) and f.result().success, t

        def send(blocks: range) -> None:
            for k in blocks:
                m = AccelBlock()
                m.header.stamp = seconds_to_stamp(k * BLOCK / RATE)
                m.sensor_id = "S1"
                m.first_index = k * BLOCK
                m.sample_rate_hz = RATE
                m.accel = np.arange(k * BLOCK, (k + 1) * BLOCK, dtype=np.float64) * 1e-4
                pub.publish(m)

        assert _spin_until(node, lambda: change.service_is_ready() and get.service_is_ready(), 60.0)
        assert state() == State.PRIMARY_STATE_UNCONFIGURED
        transition(Transition.TRANSITION_CONFIGURE)
        assert state() == State.PRIMARY_STATE_INACTIVE
        transition(Transition.TRANSITION_ACTIVATE)
        assert state() == State.PRIMARY_STATE_ACTIVE
        assert _spin_until(
            node, lambda: pub.get_subscription_count() >= 1 and node.count_publishers(out.name) >= 1
        )
        time.sleep(0.5)  # the reliable pair matched both ways
        send(range(0, 10))
        assert _spin_until(node, lambda: len(got) >= 10), len(got)

        transition(Transition.TRANSITION_DEACTIVATE)
        assert state() == State.PRIMARY_STATE_INACTIVE
        send(range(10, 20))
        _spin_until(node, lambda: len(got) > 10, 3.0)
        assert len(got) == 10  # inactive: it publishes nothing

        transition(Transition.TRANSITION_ACTIVATE)
        send(range(20, 25))
        assert _spin_until(node, lambda: len(got) >= 25), len(got)
        _spin_until(node, lambda: len(got) > 25, 1.0)
        firsts = [m.first_index for m in got]
        assert firsts == [k * BLOCK for k in range(25)]  # held blocks first, in order, once each
        samples = np.concatenate([np.asarray(m.accel) for m in got])
        np.testing.assert_array_equal(samples, np.arange(25 * BLOCK) * 1e-4)  # recorded: as they came

        transition(Transition.TRANSITION_ACTIVE_SHUTDOWN)
        assert proc.wait(timeout=30) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
        node.destroy_node()
        rclpy.try_shutdown()
        log.close()
    text = (tmp_path / "sensor.log").read_text()
    # held: the 10 blocks and their 10 episode reports (a stream's sensor says one per block)
    assert "inactive: data held until activated again" in text, text
    assert "active (20 held messages sent)" in text, text


def test_scourwatch_run_brings_every_node_up_consumers_first(tmp_path: Path) -> None:
    """Every node of a run logs its activation, the locator before any sensor and every sensor
    before the simulator (the order the launcher drives: scourwatch.graph.lifecycle)."""
    import re

    from tests.support.graph import run

    r, _ = run(
        tmp_path,
        "graph_short.yaml",
        "--params",
        str(Path(__file__).parents[1] / "data" / "params_short.yaml"),
    )
    assert r.returncode == 0, r.stdout + r.stderr
    active: dict[str, float] = {}
    for log in (tmp_path / "logs").glob("*.log"):
        for line in log.read_text().splitlines():
            m = re.match(r"\[INFO\] \[(\d+\.\d+)\] \[(\w+)\]: active", line)
            if m:
                active.setdefault(m[2], float(m[1]))
    sensors = [n for n in active if n.startswith("scour_sensor_")]
    assert len(sensors) == 4 and {"scour_locator", "scour_sim"} <= set(active), active
    assert active["scour_locator"] < min(active[s] for s in sensors) <= max(active[s] for s in sensors)
    assert max(active[s] for s in sensors) < active["scour_sim"], active


@pytest.mark.parametrize("node", ["scour_sensor_S2", "scour_record"])
def test_a_node_the_launcher_cannot_see_is_started_again_on_a_port_of_its_own(
    tmp_path: Path, node: str
) -> None:
    """``--secure``: a node whose first participant never reaches the launcher (here its profile
    lists no peer, so nothing of the run but those that list it ever meets it; in the field, a TLS
    link that never completed) is stopped and started again, still managed, on a port no one has
    used, listing every participant: the run then processes every pass and locates the pier. The
    recorder is brought up alone before anyone else starts (it listens first), and renewed the same
    way (its lone bring-up used to wait 120 s for services it would never see, then fail the run)."""
    import json

    from scourwatch.graph.lifecycle import LINK_WAIT_S
    from scourwatch.security.placement import PORTS_PER_DOMAIN, base_port
    from tests.support.graph import run

    net = tmp_path / "net"
    for cmd in (["init", str(net)], ["issue", str(net), "hub"]):
        subprocess.run([sys.executable, "-m", "scourwatch", "keys", *cmd], check=True, capture_output=True)
    mark, alone = tmp_path / "first_life_done", tmp_path / "no_peers.xml"
    wrapper = tmp_path / "no_peers_first.sh"
    wrapper.write_text(
        "#!/bin/sh\n"
        f'if [ ! -e "{mark}" ]; then touch "{mark}"\n'
        f'  sed "s#<initialPeersList>.*</initialPeersList>##" "$FASTRTPS_DEFAULT_PROFILES_FILE" > "{alone}"\n'
        f'  FASTRTPS_DEFAULT_PROFILES_FILE="{alone}" exec "$@"\nfi\nexec "$@"\n'
    )
    wrapper.chmod(0o755)
    params = Path(__file__).parents[1] / "data" / "params_short.yaml"
    r, alerts = run(tmp_path, "graph_short.yaml", "--params", str(params), "--secure", str(net),
                    "--wrap", f"{node}={wrapper}", "--bag", str(tmp_path / "bag"), timeout=400)  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    assert "<initialPeersList>" in (tmp_path / "logs" / "tls" / "scour_locator.xml").read_text()
    assert "<initialPeersList>" not in alone.read_text()  # the first life really listed no one
    said = f"{node}: not seen by the launcher {LINK_WAIT_S:g} s after its start; started again"
    assert r.stderr.count(said) == 1, r.stderr
    assert "3/3 passes processed" in r.stdout, r.stdout
    assert [(a["pass"], a["location"]) for a in alerts] == [(2, "pier")]
    plan = {s["name"]: s for s in json.loads((tmp_path / "logs" / "tls" / "plan.json").read_text())}
    renewed, base = plan[node], base_port(plan[node]["domain_id"])
    # a port no rank of the plan had (another node renewed in the same run takes another such port)
    assert base + len(plan) <= renewed["port"] < base + PORTS_PER_DOMAIN, plan
    assert renewed["participant_id"] == renewed["port"] - base
    assert len({s["port"] for s in plan.values()}) == len(plan)
    assert "active" in (tmp_path / "logs" / f"{node}.log").read_text()
