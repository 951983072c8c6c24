"""The base every scourwatch node shares: counted publishing, diagnostics, a stats file at exit."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from msgs_schema import contract
from msgs_schema.runtime import diagnostic_array


class ScourNode(Node):
    """Counts every message it publishes per topic, so a run can prove published = recorded."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.declare_parameter(
            "stats_file", "", ParameterDescriptor(description="write per-topic message counts here at exit")
        )
        self.stats_file = str(self.get_parameter("stats_file").value)
        self.published: dict[str, int] = defaultdict(int)
        self.received: dict[str, int] = defaultdict(int)
        self.diag_pub = self.create_publisher(
            contract.message_type(contract.DIAGNOSTICS.type),
            contract.DIAGNOSTICS.name,
            contract.qos_profile(contract.DIAGNOSTICS.qos),
        )

    def publish(self, publisher: Any, msg: Any) -> None:
        publisher.publish(msg)
        self.published[publisher.topic_name] += 1

    def wait_for_delivery(self, publishers: list[Any], timeout_s: float = 30.0) -> bool:
        """Block until every reliable subscriber has acknowledged everything published (before a
        publishing process exits: unacknowledged samples die with their writer)."""
        from rclpy.duration import Duration

        ok = True
        for pub in publishers:
            try:
                ok &= bool(pub.wait_for_all_acked(Duration(seconds=timeout_s)))
            except Exception:
                pass
        return ok

    def publish_diagnostics(self, level: int, message: str, values: dict[str, Any]) -> None:
        self.publish(self.diag_pub, diagnostic_array(self, level, message, values))

    def stats(self) -> dict[str, Any]:
        return {"node": self.get_name(), "published": dict(self.published), "received": dict(self.received)}

    def on_shutdown(self) -> None:
        if self.stats_file:
            Path(self.stats_file).write_text(json.dumps(self.stats()))
