"""Back-pressure (issue 18): a producer never runs more than a bounded number of blocks ahead of its
slowest live consumer, so a slow consumer loses nothing at any requested pace."""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from msgs_schema import contract
from scour_ros.flow import FlowGate, source_topic

RAW = {s: contract.raw(s).name for s in contract.SENSORS}


def test_source_topic_maps_block_streams_to_the_sims_raw_stream():
    assert source_topic("/bridge/raw/S3") == "/bridge/raw/S3"
    assert source_topic("/bridge/sensor/S3") == "/bridge/raw/S3"
    assert source_topic("/bridge/sensor/S3/departure") is None
    assert source_topic("/clock") is None


def test_gate_waits_for_the_slowest_live_consumer_only():
    gate = FlowGate(max_lag_blocks=100, stale_s=0.2)
    published = {RAW["S1"]: 0}
    gate.report("sensor_S1", "0", {RAW["S1"]: 0}, published)
    gate.report("locator", "0", {"/bridge/sensor/S1": 0}, published)
    published[RAW["S1"]] = 150
    gate.report("sensor_S1", "0", {RAW["S1"]: 150}, published)
    gate.report("locator", "0", {"/bridge/sensor/S1": 30}, published)
    assert gate.lag(published) == (120, "locator on /bridge/sensor/S1")
    assert gate.must_wait(published)
    gate.report("locator", "0", {"/bridge/sensor/S1": 60}, published)
    assert not gate.must_wait(published)  # 90 behind: within the bound
    # A consumer silent for longer than stale_s while far behind is taken for dead...
    published[RAW["S1"]] = 400
    gate.report("sensor_S1", "0", {RAW["S1"]: 400}, published)
    assert gate.must_wait(published)
    time.sleep(0.25)
    gate.report("sensor_S1", "0", {RAW["S1"]: 400}, published)
    assert not gate.must_wait(published)
    # ...and its restart is a new life that starts level, whatever its dead life missed.
    gate.report("locator", "1", {"/bridge/sensor/S1": 5}, published)
    assert gate.lag(published) == (0, "")
    published[RAW["S1"]] = 600
    gate.report("sensor_S1", "0", {RAW["S1"]: 600}, published)
    assert gate.lag(published) == (200, "locator on /bridge/sensor/S1")


SLOW_CONSUMER = r"""
import os, sys, time
from scour_ros.runtime import localhost_defaults
os.environ.update(localhost_defaults())
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from msgs_schema import contract
from scour_ros.node_base import ScourNode
from scour_msgs.msg import AccelBlock

rclpy.init()
node = ScourNode("slow_consumer")
seen = {}
def on_block(msg, topic):
    seen.setdefault(topic, set()).add((msg.pass_id, msg.first_index))
    node.took_block(topic)
    time.sleep(0.003)  # a consumer slower than the sim
for s in contract.SENSORS:
    t = contract.raw(s).name
    node.create_subscription(AccelBlock, t, lambda m, t=t: on_block(m, t),
                             QoSProfile(depth=int(sys.argv[1]), reliability=ReliabilityPolicy.RELIABLE))
deadline = time.monotonic() + float(sys.argv[2])
last = None  # quiet for 4 s once blocks have come: done (the sim may take a while to start)
while time.monotonic() < deadline and (last is None or time.monotonic() - last < 4.0):
    n = sum(len(v) for v in seen.values())
    rclpy.spin_once(node, timeout_sec=0.1)
    if sum(len(v) for v in seen.values()) > n:
        last = time.monotonic()
print(sum(len(v) for v in seen.values()), flush=True)
node.destroy_node()
rclpy.try_shutdown()
"""


def _run_slow_consumer(tmp_path: Path, domain: str, max_lag: int) -> tuple[int, int]:
    """(blocks published by the sim, blocks the slow consumer got) for one unpaced pass."""
    rclpy = pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed")  # noqa: F841
    pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")
    scenario = tmp_path / "one.yaml"
    scenario.write_text("seed: 3\nfree_vibration_s: 40\npasses:\n  - {speed_kmh: 100, road_class: A}\n")
    stats = tmp_path / f"sim_{max_lag}.json"
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": domain}
    consumer = subprocess.Popen(
        [sys.executable, "-c", SLOW_CONSUMER, "100", "120"], stdout=subprocess.PIPE, text=True, env=env
    )
    sim = subprocess.run(
        [sys.executable, "-m", "scour_sim_node.node", "--ros-args", "-p", f"scenario_file:={scenario}",
         "-p", "realtime_factor:=0.0", "-p", "subscribers_per_raw_topic:=1",
         "-p", "subscribers_per_sensor_topic:=0", "-p", f"max_lag_blocks:={max_lag}",
         "-p", f"stats_file:={stats}"],
        capture_output=True, text=True, env=env, timeout=180,
    )  # fmt: skip
    got, _ = consumer.communicate(timeout=180)
    assert sim.returncode == 0, sim.stdout + sim.stderr
    import json

    published = sum(n for t, n in json.loads(stats.read_text())["published"].items() if t in RAW.values())
    return published, int(got.strip().splitlines()[-1])


def test_a_slow_consumer_loses_nothing_at_an_unlimited_pace(tmp_path):
    """The sim unpaced, a consumer that takes 3 ms a block through a 100-deep reader queue: with the
    gate (40 blocks) it gets every block; with a gate wider than its queue (4000) it loses some —
    the measure can fail."""
    published, got = _run_slow_consumer(tmp_path, str(90 + os.getpid() % 8), max_lag=40)
    assert published > 700 and got == published
    published, got = _run_slow_consumer(tmp_path, str(91 + os.getpid() % 8), max_lag=4000)
    assert got < published


def test_a_signal_during_a_publish_waits_until_the_publish_is_counted():
    """The soak's count (published = in the bag) held only if a publish and its count are one step
    for SIGINT: the handler defers inside ``publishing()`` and raises once both are done."""
    from scour_ros import runtime

    counted = []
    with pytest.raises(KeyboardInterrupt):
        with runtime.publishing():
            runtime._interrupt(2, None)  # the signal lands during the publish's C call
            counted.append(1)  # …and the count still happens
    assert counted == [1] and not runtime._Interrupts.pending and runtime._Interrupts.held == 0
    with pytest.raises(KeyboardInterrupt):
        runtime._interrupt(2, None)  # outside a publish: at once
    with runtime.publishing():
        pass  # no signal: nothing raised


class _Turns:
    """An executor whose second turn is where a signal lands (as in rclpy's Task constructor)."""

    def __init__(self) -> None:
        self.finished: list[int] = []
        self.removed = False
        self.context = self

    def ok(self) -> bool:
        return True

    def add_node(self, node: object) -> None:
        pass

    def remove_node(self, node: object) -> None:
        self.removed = True

    def spin_once(self, node: object = None, timeout_sec: float | None = None) -> None:
        from scour_ros import runtime

        if len(self.finished) == 1:
            runtime._interrupt(2, None)
        self.finished.append(len(self.finished))

    def get_global_executor(self) -> "_Turns":
        return self


def test_a_signal_lands_between_executor_turns_never_inside_one(monkeypatch):
    """CI: a SIGINT raised inside rclpy's executor, in a Task's first lines, left a half-built
    task whose ``__del__`` wrote a traceback to the node's log; the turn now finishes first."""
    from scour_ros import runtime

    turns = _Turns()
    with pytest.raises(KeyboardInterrupt):
        runtime._spin(turns, node=object())
    assert turns.finished == [0, 1] and turns.removed  # the interrupted turn ran to its end
    assert not runtime._Interrupts.pending and runtime._Interrupts.held == 0

    fake = _Turns()
    fake.finished.append(0)  # the next turn is the interrupted one
    monkeypatch.setitem(sys.modules, "rclpy", fake)
    with pytest.raises(KeyboardInterrupt):
        runtime.rclpy_spin_once(object(), 0.0)
    assert fake.finished == [0, 1]


def test_an_interrupt_outlives_an_exception_that_a_caller_catches():
    """A signal held while an exception leaves ``publishing()`` stays pending: had it been
    dropped with the exception, a caller that catches the exception would keep spinning and the
    launcher's SIGINT would be lost (the node then only goes at SIGKILL)."""
    from scour_ros import runtime

    try:
        with runtime.publishing():
            runtime._interrupt(2, None)
            raise RuntimeError("publish failed")
    except RuntimeError:
        pass
    assert runtime._Interrupts.pending
    with pytest.raises(KeyboardInterrupt):
        with runtime.publishing():
            pass  # the next step out raises it
    assert not runtime._Interrupts.pending and runtime._Interrupts.held == 0


def test_an_interrupt_raised_inside_a_c_callback_is_kept_for_the_next_turn(monkeypatch):
    """CI: SIGINT landed while numba's JIT called back into Python (its cache notify as the sim's
    kernel loaded at the first pass); Python printed 'Exception ignored on calling ctypes callback
    function' and dropped it, and the sim played its whole scenario. The node's unraisable hook
    keeps it pending: the next turn raises it, and nothing is printed."""
    import ctypes
    import io

    from scour_ros import runtime

    def callback() -> None:
        runtime._interrupt(2, None)  # not held: raised at once, inside the C call

    err = io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    monkeypatch.setattr(sys, "unraisablehook", runtime._unraisable)
    ctypes.CFUNCTYPE(None)(callback)()  # Python cannot raise out of a ctypes callback
    assert runtime._Interrupts.pending and err.getvalue() == ""
    with pytest.raises(KeyboardInterrupt):
        with runtime.publishing():
            pass  # the next publish or executor turn
    assert not runtime._Interrupts.pending
    monkeypatch.setattr(sys, "unraisablehook", runtime._unraisable)
    ctypes.CFUNCTYPE(None)(lambda: 1 / 0)()  # any other exception: reported as before
    assert "ZeroDivisionError" in err.getvalue() and not runtime._Interrupts.pending
