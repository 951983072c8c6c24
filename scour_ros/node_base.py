"""The base every scourwatch node shares: the managed life cycle, counted publishing, diagnostics,
a stats file at exit.

Every node is a lifecycle node (``rclpy.lifecycle``, the standard ``lifecycle_msgs`` services):
``configure`` reads and checks its parameters and opens its publishers and subscriptions;
``activate`` lets its data out; ``deactivate`` holds it (what it publishes meanwhile is kept, in
order, and sent on the next activation: nothing lost, nothing twice); ``shutdown`` ends the
process. With ``autostart`` (the default: a node started by hand) it configures and activates
itself; ``scourwatch run`` starts every node with ``autostart:=false`` and drives the transitions
in order, consumers first. Diagnostics and flow reports are control traffic: always sent."""

from __future__ import annotations

import copy
import json
import os
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn

from msgs_schema import contract
from scour_ros.flow import FlowReporter
from scour_ros.runtime import diagnostic_array, publishing, qos_profile

LIVE_VIEW_NODES = ("scour_foxglove",)
"""Nodes that only watch (the Foxglove bridge): producers neither wait for them nor count them."""
READY_NODES = ("scour_sensor_",)
"""Consumers that say on /bridge/flow when their own outputs have matched their readers: a
producer waits for that before its first block (``wait_until_consumers_ready``)."""
UNNAMED_NODES = ("_CREATED_BY_BARE_DDS_APP_", "_NODE_NAME_UNKNOWN_")
"""What rmw_fastrtps calls an endpoint whose participant's node names have not arrived yet (Jazzy
says the second: for ≈ 10 ms after the Foxglove bridge started, its subscriptions went by that name,
a replay counted them as its sensors and played the bag before the sensors were up — CI)."""


class ScourNode(LifecycleNode):
    """Counts every message it publishes per topic, so a run can prove published = recorded."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.declare_parameter(
            "stats_file", "", ParameterDescriptor(description="write per-topic message counts here at exit")
        )
        self.declare_parameter(
            "autostart", True, ParameterDescriptor(description="configure and activate at once (else wait)")
        )
        self.autostart = bool(self.get_parameter("autostart").value)
        self.active = False
        self.active_since: float | None = None
        """When it was last activated (monotonic s; None: not yet)."""
        self.finished = False
        """The shutdown transition came: the process ends."""
        self.fatal: BaseException | None = None
        """What a transition raised: the process ends with it (one line, the usual exit code)."""
        self._paused: list[tuple[Any, Any]] = []
        self.restarts = int(os.environ.get("SCOURWATCH_RESTARTS", "0") or 0)
        """How often the launcher restarted this node; each life writes its own stats file."""
        stats = str(self.get_parameter("stats_file").value)
        if stats and self.restarts:
            stats = str(Path(stats).with_suffix(f".life{self.restarts}.json"))
        self.stats_file = stats
        self.published: dict[str, int] = defaultdict(int)
        self.received: dict[str, int] = defaultdict(int)
        self._rates: dict[str, tuple[float, int]] = {}
        self.flow = FlowReporter(self, self.restarts)
        """Reports the blocks this node has taken (``took_block``) on /bridge/flow: back-pressure."""
        self.diag_pub = self.create_publisher(
            contract.message_type(contract.DIAGNOSTICS.type),
            contract.DIAGNOSTICS.name,
            qos_profile(contract.DIAGNOSTICS.qos),
        )
        self._control = {id(self.diag_pub), id(self.flow.pub)}

    # -- the life cycle --------------------------------------------------------------------------

    def configure(self) -> None:
        """The node's own configuration: parameters read and checked, publishers and
        subscriptions opened, timers made (each node overrides it)."""

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            self.configure()
        except BaseException as exc:  # rclpy would swallow it: kept, and the process ends with it
            self.fatal = exc
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = True
        self.active_since = time.monotonic()
        held, self._paused = self._paused, []
        for pub, msg in held:
            self.publish(pub, msg)
        self.get_logger().info(f"active{f' ({len(held)} held messages sent)' if held else ''}")
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = False
        self.get_logger().info("inactive: data held until activated again")
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.finished = True
        return TransitionCallbackReturn.SUCCESS

    def bring_up(self) -> None:
        """Autostart: configure and activate now (a failed configure raises what it raised)."""
        self.trigger_configure()
        if self.fatal is not None:
            raise self.fatal
        self.trigger_activate()

    def wait_while_inactive(self) -> None:
        """A producer's loop: hold here (serving the lifecycle services) until active."""
        from scour_ros.runtime import rclpy_spin_once

        while not self.active and not self.finished:
            if self.fatal is not None:
                raise self.fatal
            rclpy_spin_once(self, 0.05)

    def graph_readers(self, topic: str) -> int:
        """Subscriptions on ``topic`` that the graph waits for: every one but a live view's
        (``LIVE_VIEW_NODES``), which may join late and must not hold the data back, nor count for
        a reader that has not come yet."""
        return self.graph_subscriptions(topic)[0]

    def graph_subscriptions(self, topic: str) -> tuple[int, int]:
        """(graph readers, live views) subscribed to ``topic``, as discovery knows them. An endpoint
        whose node is not named yet is neither: for a moment after a node starts its endpoints are
        discovered before its name, and a replay took the Foxglove bridge's, unnamed, for a sensor
        and played the whole bag before the sensors were up."""
        infos = [
            i
            for i in self.get_subscriptions_info_by_topic(topic)
            if i.node_name and not i.node_name.startswith(UNNAMED_NODES)
        ]
        views = sum(1 for i in infos if i.node_name.startswith(LIVE_VIEW_NODES))
        return len(infos) - views, views

    def wait_until_consumers_ready(
        self,
        publishers: dict[str, Any],
        reported: Callable[[], set[str]],
        timeout_s: float,
        expected: dict[str, int] | None = None,
    ) -> list[str]:
        """Before a producer's first block: until each of its publishers has matched every graph
        reader discovery knows on its topic, and every ``READY_NODES`` consumer among them has
        said on /bridge/flow (``reported()``: the node names heard) that its own outputs are
        matched. Discovery is pairwise: the sim seeing the locator says nothing of whether a
        sensor's writer has matched it, and a sensor holding its first blocks past the locator's
        patience left a pass decided without it (CI, replay of the sample bag). Spins the node
        (the flow reports); at most ``timeout_s``; returns who was still not ready ([] = all).
        ``expected`` (topic → readers): fewer known readers is waiting too, so a consumer that gave
        up and is being started again (its endpoints gone from discovery) is waited for."""
        from scour_ros.runtime import rclpy_spin_once

        expected = expected or {}
        deadline = time.monotonic() + timeout_s
        while True:
            waiting: list[str] = []
            heard = reported()
            for topic, pub in publishers.items():
                readers = self.graph_readers(topic)
                if pub.get_subscription_count() < readers:
                    waiting.append(f"{topic} ({pub.get_subscription_count()}/{readers} matched)")
                elif readers < expected.get(topic, 0):
                    waiting.append(f"{topic} ({readers}/{expected[topic]} readers)")
                for info in self.get_subscriptions_info_by_topic(topic):
                    name = info.node_name
                    if name.startswith(READY_NODES) and name not in heard and name not in waiting:
                        waiting.append(name)
            if not waiting or time.monotonic() >= deadline:
                return waiting
            rclpy_spin_once(self, 0.05)

    def took_block(self, topic: str) -> None:
        """Count one sample block taken from ``topic`` (reported for the producers' back-pressure)."""
        self.received[topic] += 1
        self.flow.took(self.received)

    def publish(self, publisher: Any, msg: Any) -> None:
        if not self.active and id(publisher) not in self._control:
            self._paused.append((publisher, copy.deepcopy(msg)))  # callers reuse their messages
            return
        with publishing():  # counted if and only if sent, whenever a signal comes
            publisher.publish(msg)
            self.published[publisher.topic_name] += 1

    def wait_for_delivery(self, publishers: list[Any], timeout_s: float = 30.0) -> bool:
        """Block until every reliable subscriber has acknowledged everything published (before a
        publishing process exits: unacknowledged samples die with their writer). One deadline
        for all publishers; a sample lost on the wire is only repaired after the writer's next
        heartbeat (Fast DDS: 3 s), so the exit path allows more than that."""
        from rclpy.duration import Duration

        deadline = time.monotonic() + timeout_s
        ok = True
        for pub in publishers:
            try:
                # In slices: a blocking C call would hold off SIGINT for the whole wait (a reader
                # that crashed stays matched until its lease expires, and is never going to ack).
                while not pub.wait_for_all_acked(
                    Duration(nanoseconds=int(min(0.5, max(0.0, deadline - time.monotonic())) * 1e9))
                ):
                    if time.monotonic() >= deadline:
                        ok = False
                        break
            except Exception as exc:
                self.get_logger().warning(f"{pub.topic_name}: cannot wait for acknowledgements: {exc}")
                ok = False
        return ok

    def rate(self, key: str, count: int) -> float:
        """Per second since the last call for ``key`` (0 on the first): the message rates of
        /diagnostics."""
        now = time.monotonic()
        t, c = self._rates.get(key, (now, count))
        self._rates[key] = (now, count)
        return (count - c) / (now - t) if now > t else 0.0

    def publish_diagnostics(self, level: int, message: str, values: dict[str, Any]) -> None:
        self.publish(self.diag_pub, diagnostic_array(self, level, message, values))
        if any(self.received.values()):
            self.flow.report(self.received)  # the status tick also says where this node has got to

    def stats(self) -> dict[str, Any]:
        return {"node": self.get_name(), "published": dict(self.published), "received": dict(self.received)}

    def goodbye(self) -> None:
        if self._paused:
            self.get_logger().warning(f"{len(self._paused)} held messages not sent: never activated again")
        self.flow.report(self.received)
        # Let the reliable subscribers (the recorder) acknowledge what is still in flight, so that
        # every message counted as published is also in the bag.
        if not self.wait_for_delivery(list(self.publishers), timeout_s=5.0):
            self.get_logger().warning("some messages were not acknowledged before exit")
        self.write_stats()

    def write_stats(self) -> None:
        if self.stats_file:
            Path(self.stats_file).write_text(json.dumps(self.stats()))
