"""scour-record: records every topic to a rosbag2-compatible MCAP bag folder.

Subscribes raw (CDR bytes) to every topic of the contract at start, with the contract's QoS (so it
is listening before the graph starts talking), and to any other topic as it appears. Log time is
the reception time, publish time the writer's source timestamp. SIGINT closes the bag cleanly;
SIGKILL loses at most the chunk being filled (``scourwatch bag recover``).
"""

from __future__ import annotations

import errno
import json
import sys
import time
from typing import Any

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from bridge_model.bridge_file import sensor_names
from msgs_schema import contract, params, signing
from scour_ros.node_base import ScourNode
from scour_ros.runtime import spin_node
from scourwatch.bag.rosbag2 import BagError, BagWriter, qos_dict
from scourwatch.bag.schema import SchemaError, full_definition, type_hash

SKIP = {"/rosout", "/parameter_events", *contract.unrecorded_topics()}
SKIP_SUFFIXES = ("/transition_event",)
"""Each lifecycle node's state changes: rcl publishes them, not the node, so they cannot be
counted against what the nodes published (published = recorded); the nodes' logs say them."""


def _skipped(topic: str) -> bool:
    return topic in SKIP or topic.endswith(SKIP_SUFFIXES)


class Recorder(ScourNode):
    def __init__(self) -> None:
        super().__init__("scour_record")

    def configure(self) -> None:
        """Lifecycle configure: parameters read and checked, publishers and subscriptions opened."""
        v = params.declare(self, "scour_record")
        folder = v["bag"]
        if not folder:
            raise ValueError("parameter bag is required")
        self.writer = BagWriter(folder, chunk_size=v["chunk_size"])
        self.trusted = signing.load_trusted(v["alert_signers"]) if v["alert_signers"] else {}
        self.alerts_trusted = 0
        self.alerts_flagged: list[dict[str, Any]] = []
        """Every alert not signed by a trusted signer: its index on /scour/alerts, when, why."""
        self._update_flags()
        self.subs: dict[str, Any] = {}
        self.failed: str | None = None
        for t in contract.all_topics(sensor_names(v["bridge_file"])):
            if not t.recorded:
                continue
            self._subscribe(t.name, t.type, t.qos)
        self._discover()
        self.create_timer(v["discovery_period_s"], self._discover)
        self.create_timer(1.0, self._diagnose)
        self.get_logger().info(f"recording to {folder}")

    def _subscribe(self, name: str, type_name: str, qos: contract.Qos | None) -> None:
        if name in self.subs or _skipped(name):
            return
        try:
            msg_type = contract.message_type(type_name)
            definition = full_definition(type_name)
        except (ImportError, AttributeError, ValueError, SchemaError) as exc:
            self.get_logger().warning(f"{name}: cannot record type {type_name}: {exc}")
            self.subs[name] = None
            return
        q = qos or contract.Qos("reliable", "volatile", 1000)
        self.writer.add_topic(
            name,
            type_name,
            definition,
            [qos_dict(q.reliability, q.durability, q.depth)],
            type_hash(type_name),
        )
        profile = QoSProfile(
            depth=q.depth,
            reliability=ReliabilityPolicy.RELIABLE
            if q.reliability == "reliable"
            else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL
            if q.durability == "transient_local"
            else DurabilityPolicy.VOLATILE,
        )

        def on_message(
            data: Any, info: Any
        ) -> None:  # rclpy passes the message info to a 2-argument callback
            self._on_message(name, data, info)

        callback: Any = on_message
        self.subs[name] = self.create_subscription(msg_type, name, callback, profile, raw=True)

    def _discover(self) -> None:
        for name, types in self.get_topic_names_and_types():
            if name not in self.subs and not _skipped(name) and types:
                self._subscribe(name, types[0], None)

    def _on_message(self, topic: str, data: bytes, info: dict[str, Any]) -> None:
        if self.failed:
            return
        try:
            self.writer.write(topic, data, int(info["received_timestamp"]), int(info["source_timestamp"]))
            if topic == contract.ALERTS.name:
                self._verify_alert(data, int(info["received_timestamp"]))
            self.took_block(topic)  # counts every message; only block streams enter the flow report
        except OSError as exc:
            self.failed = f"write failed ({errno.errorcode.get(exc.errno or 0, exc.errno)}: {exc.strerror})"
            self.get_logger().error(f"{self.failed}; stopping the recording, the bag stays readable")
            self._close()
            self._diagnose()  # say so at once, not at the next tick

    def _verify_alert(self, data: bytes, log_time_ns: int) -> None:
        """Flag, in the bag's metadata, an alert no trusted signer signed (``msgs_schema.signing``)."""
        from rclpy.serialization import deserialize_message

        index = self.alerts_trusted + len(self.alerts_flagged)
        try:
            msg = deserialize_message(data, contract.message_type(contract.ALERTS.type))
            verdict = signing.check(msg, self.trusted)
        except Exception as exc:  # a malformed sample: flagged, never a crash of the recording
            self.alerts_flagged.append(
                {"index": index, "log_time_ns": log_time_ns, "reason": f"unreadable ({exc})"}
            )
        else:
            if verdict.trusted:
                self.alerts_trusted += 1
            else:
                self.alerts_flagged.append(
                    {
                        "index": index,
                        "log_time_ns": log_time_ns,
                        "pass": int(msg.pass_id),
                        "signer": verdict.signer,
                        "reason": verdict.reason,
                    }
                )
                self.get_logger().warning(
                    f"/scour/alerts #{index} (pass {msg.pass_id}) flagged: {verdict.reason}"
                )
        self._update_flags()

    def _update_flags(self) -> None:
        self.writer.custom_data = {
            "scourwatch.alerts_trusted": str(self.alerts_trusted),
            "scourwatch.alerts_flagged": str(len(self.alerts_flagged)),
            "scourwatch.alerts_flags": json.dumps(self.alerts_flagged),
            "scourwatch.alert_signers": ",".join(sorted(self.trusted)) or "none (every alert is flagged)",
        }

    def _diagnose(self) -> None:
        level = 2 if self.failed else 0
        self.publish_diagnostics(
            level,
            self.failed or "recording",
            {
                "messages": sum(self.received.values()),
                "messages_per_s": f"{self.rate('messages', sum(self.received.values())):.1f}",
                "topics": len(self.writer.topics),
                "bytes": self.writer.size_bytes,
                "alerts_trusted": self.alerts_trusted,
                "alerts_flagged": len(self.alerts_flagged),
            },
        )

    def _close(self) -> None:
        try:
            self.writer.close()
        except (OSError, BagError) as exc:
            self.get_logger().error(f"closing the bag failed: {exc}")

    def goodbye(self) -> None:
        for timer in self.timers:  # no new discovery or diagnostics of our own while draining
            timer.cancel()
        self._drain()
        self._close()
        super().goodbye()

    def _drain(self, quiet_s: float = 0.3, limit_s: float = 3.0) -> None:
        """Take what DDS has already acknowledged but the executor has not yet handed over: stopped
        mid-spin, a recorder would otherwise drop the others' last messages (seen: the locator's
        final diagnostics). Spins until ``quiet_s`` passes with nothing new, at most ``limit_s``."""
        import rclpy

        t_end = time.monotonic() + limit_s
        last = sum(self.received.values())
        quiet_until = time.monotonic() + quiet_s
        try:
            while time.monotonic() < min(t_end, quiet_until):
                rclpy.spin_once(self, timeout_sec=0.05)
                now = sum(self.received.values())
                if now != last:
                    last, quiet_until = now, time.monotonic() + quiet_s
        except Exception:  # the context may already be gone (a signal rclpy handled itself)
            pass


def main(args: Any = None) -> int:
    return spin_node(Recorder, None if args is None else [sys.argv[0], *args], kind="scour_record")


if __name__ == "__main__":
    sys.exit(main())
