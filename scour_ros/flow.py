"""Back-pressure: producers of sample blocks (the sim, scour-replay) never run more than a bounded
number of blocks ahead of their slowest live consumer.

Every node that takes blocks (sensors, locator, recorder) reports on ``/bridge/flow`` how many it
has taken per topic (``FlowReporter``, every ``FLOW_EVERY`` blocks). A producer keeps the latest
report of each node life and waits while any live one is more than ``max_lag_blocks`` behind what
it has published of that block stream (``FlowGate``). Reliable DDS repairs losses on the wire, but
a keep-last reader history drops what its node has not taken in time: this keeps every consumer
inside its history depth, so any requested pace is lossless and the graph runs at its capacity.

A node life is counted from its first report (a restarted node starts level: what its dead life
missed is not waited for); one silent for ``stale_s`` while behind is taken for dead.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from msgs_schema import contract

FLOW_EVERY = 25
"""A consumer reports after taking this many blocks (and on its status timer)."""


_BLOCK_PREFIXES = (contract.raw("").name, contract.sensor("").name)
"""/bridge/raw/ and /bridge/sensor/: a sensor's block streams are these followed by its name."""


def source_topic(topic: str) -> str | None:
    """The producer's block stream a consumed topic follows: raw and noisy blocks of one sensor
    (any bridge's sensor names) come 1:1 from the sim's raw stream (a sensor's injected gap or
    duplicate moves it by a block)."""
    for prefix in _BLOCK_PREFIXES:
        name = topic[len(prefix) :] if topic.startswith(prefix) else ""
        if name and "/" not in name:
            return contract.raw(name).name
    return None


@dataclass
class _Life:
    offset: dict[str, int]
    """Per consumed topic: published − taken when this life first reported (its starting lag)."""
    taken: dict[str, int]
    wall: float


@dataclass
class FlowGate:
    """The producer's side: how far the slowest live consumer is behind."""

    max_lag_blocks: int = 1000
    stale_s: float = 10.0
    lives: dict[tuple[str, str], _Life] = field(default_factory=dict)

    def report(self, node: str, life: str, taken: dict[str, int], published: dict[str, int]) -> None:
        now = time.monotonic()
        key = (node, life)
        streams = {t: n for t, n in taken.items() if source_topic(t) is not None}
        if key not in self.lives:
            for k in [k for k in self.lives if k[0] == node]:
                del self.lives[k]  # a new life of this node: the old one is gone
            offset = {t: max(0, published.get(source_topic(t) or "", 0) - n) for t, n in streams.items()}
            self.lives[key] = _Life(offset, dict(streams), now)
        else:
            life_state = self.lives[key]
            for t, n in streams.items():
                if t not in life_state.offset:
                    life_state.offset[t] = max(0, published.get(source_topic(t) or "", 0) - n)
            life_state.taken.update(streams)
            life_state.wall = now

    def lag(self, published: dict[str, int]) -> tuple[int, str]:
        """Blocks the slowest live consumer is behind, and who (0, '' if nobody is)."""
        now = time.monotonic()
        worst, who = 0, ""
        for (node, _), life in self.lives.items():
            for t, n in life.taken.items():
                behind = published.get(source_topic(t) or "", 0) - life.offset[t] - n
                if behind > self.max_lag_blocks and now - life.wall > self.stale_s:
                    continue  # silent and far behind: dead (its restart starts a new life)
                if behind > worst:
                    worst, who = behind, f"{node} on {t}"
        return worst, who

    def must_wait(self, published: dict[str, int]) -> bool:
        return self.lag(published)[0] > self.max_lag_blocks


class FlowReporter:
    """The consumer's side: count blocks taken and report them every FLOW_EVERY."""

    def __init__(self, node: Any, life: int) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        from scour_ros.runtime import qos_profile

        self._types = (DiagnosticArray, DiagnosticStatus, KeyValue)
        self.node, self.life = node, str(life)
        self.pub = node.create_publisher(DiagnosticArray, contract.FLOW.name, qos_profile(contract.FLOW.qos))
        self._since = 0

    def took(self, counts: dict[str, int]) -> None:
        """One more block taken (``counts``: the node's received counts per topic)."""
        self._since += 1
        if self._since >= FLOW_EVERY:
            self.report(counts)

    def report(self, counts: dict[str, int]) -> None:
        self._since = 0
        arr_t, status_t, kv_t = self._types
        arr = arr_t()
        arr.header.stamp = self.node.get_clock().now().to_msg()
        status = status_t(name=self.node.get_name(), hardware_id=self.life, message="flow")
        status.values = [kv_t(key=t, value=str(n)) for t, n in counts.items() if source_topic(t) is not None]
        arr.status = [status]
        self.node.publish(self.pub, arr)


def read_report(msg: Any) -> list[tuple[str, str, dict[str, int]]]:
    """(node, life, taken per topic) of each status in a /bridge/flow message."""
    out = []
    for st in msg.status:
        try:
            out.append((st.name, st.hardware_id, {kv.key: int(kv.value) for kv in st.values}))
        except ValueError:
            continue  # not a flow report
    return out
