"""``scourwatch echo`` and ``scourwatch topics``: what ``ros2 topic echo`` / ``ros2 topic list -v``
would show, for a machine whose ROS 2 comes from PyPI wheels without the ``ros2`` CLI.

Subscriptions take the contract's QoS, so a late ``echo /scour/alerts`` still gets the alerts
(transient local) and a block topic is read at the depth the producers keep. Messages print as
YAML documents separated by ``---``, like ``ros2 topic echo``.

Alerts are verified against the trusted signers (``--trust``; default this machine's local
signer): a trusted one prints as the message, headed ``# TRUSTED (signed by …)``; any other prints
as ``trust: UNTRUSTED: why`` with the fields it claimed under ``claimed:`` — never as scour.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import yaml

from msgs_schema import contract, signing
from msgs_schema.records import LOCATION_CODE, SUPPORT_CODE
from scour_ros.runtime import localhost_defaults


def to_plain(msg: Any, arrays: bool = True) -> Any:
    """A ROS message as plain Python (dicts in field order, lists, numbers, strings)."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: to_plain(getattr(msg, name), arrays) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (bytes, bytearray)):
        return list(msg) if len(msg) != 1 else msg[0]
    if isinstance(msg, str):
        return msg
    if hasattr(msg, "__len__") and not isinstance(msg, dict):
        if not arrays and len(msg) > 0 and not hasattr(msg[0], "get_fields_and_field_types"):
            return f"<array of {len(msg)}>"
        return [to_plain(v, arrays) for v in msg]
    if hasattr(msg, "item"):  # numpy scalar
        return msg.item()
    if isinstance(msg, float) and not math.isfinite(msg):
        return str(msg)
    return msg


def to_yaml(msg: Any, arrays: bool = True) -> str:
    return yaml.safe_dump(to_plain(msg, arrays), sort_keys=False, allow_unicode=True, width=100)


def alert_plain(msg: Any, arrays: bool = True) -> dict[str, Any]:
    """An alert's fields, readable: its location code followed by its name, the signature as one
    hex string (not a list of 64 numbers)."""
    names = {code: name for name, code in LOCATION_CODE.items()}
    out: dict[str, Any] = {}
    for k, v in to_plain(msg, arrays).items():
        out[k] = v
        if k == "location":
            one = list(msg.supports)[:1] if int(v) == SUPPORT_CODE else ["unknown"]
            out["location_name"] = names.get(int(v), one[0] if one else "unknown")
    out["signature"] = bytes(msg.signature).hex()
    return out


def alert_document(msg: Any, trusted: dict[str, Any], arrays: bool = True) -> str:
    """An alert as ``echo`` prints it: the message if a trusted signer signed it, else its verdict
    with what it claimed set apart (a reader of ``location`` finds none)."""
    verdict = signing.check(msg, trusted)

    def dump(doc: Any) -> str:
        return yaml.safe_dump(doc, sort_keys=False, allow_unicode=True, width=150)

    if verdict.trusted:
        return f"# {verdict.label()}\n" + dump(alert_plain(msg, arrays))
    doc = {"trust": f"UNTRUSTED: {verdict.reason}", "claimed": alert_plain(msg, arrays)}
    return f"# {verdict.label()}\n" + dump(doc)


def contract_topic(name: str) -> contract.Topic:
    """The contract's entry for a topic name (ValueError listing them for an unknown one)."""
    topics = {t.name: t for t in contract.all_topics()}
    if name not in topics:
        raise ValueError(f"{name}: not a topic of the contract (known: {', '.join(sorted(topics))})")
    return topics[name]


def _init(domain_id: int) -> Any:
    os.environ.update(localhost_defaults(domain_id=domain_id))
    import rclpy

    rclpy.init(args=[])
    return rclpy


def echo(
    topic: str,
    domain_id: int,
    count: int | None = None,
    timeout_s: float | None = None,
    arrays: bool = True,
    out: Callable[[str], None] = print,
    trusted: dict[str, Any] | None = None,
) -> int:
    """Print messages of ``topic`` until ``count`` arrived or ``timeout_s`` passed; how many came.
    Alerts are verified against ``trusted`` (signer → public key; None or empty: none trusted)."""
    entry = contract_topic(topic)
    is_alert = entry.name == contract.ALERTS.name
    rclpy = _init(domain_id)
    from rclpy.executors import ExternalShutdownException

    from scour_ros.runtime import qos_profile

    got = 0
    try:
        node = rclpy.create_node("scourwatch_echo")

        def on_msg(msg: Any) -> None:
            nonlocal got
            if count is None or got < count:
                got += 1
                text = alert_document(msg, trusted or {}, arrays) if is_alert else to_yaml(msg, arrays)
                out(text + "---")

        node.create_subscription(contract.message_type(entry.type), topic, on_msg, qos_profile(entry.qos))
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while count is None or got < count:
            if deadline is not None and time.monotonic() >= deadline:
                break
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):  # Ctrl-C, or rclpy's handler of SIGINT
        pass
    finally:
        rclpy.try_shutdown()
    return got


@dataclass(frozen=True)
class TopicInfo:
    name: str
    types: tuple[str, ...]
    publishers: int
    subscribers: int
    rate_hz: float
    """Messages per second received over the listening time (NaN: not a contract topic)."""


DISCOVERY_QUIET_S = 1.5
"""``topics``: discovery is taken as done once no new topic has appeared for this long."""
DISCOVERY_MAX_S = 15.0


def topics(domain_id: int, listen_s: float = 3.0) -> list[TopicInfo]:
    """Every topic seen on the domain, with its publishers, subscribers and (for the contract's
    topics) the message rate heard over ``listen_s``. Discovery comes first: until no new topic
    has appeared for ``DISCOVERY_QUIET_S`` (at most ``DISCOVERY_MAX_S``); the latched history a
    transient-local topic replays on matching arrives then and is not counted as rate."""
    rclpy = _init(domain_id)
    from scour_ros.runtime import qos_profile

    counts: dict[str, int] = {}
    try:
        node = rclpy.create_node("scourwatch_topics")
        for t in contract.all_topics():
            counts[t.name] = 0

            def on_msg(_msg: Any, name: str = t.name) -> None:
                counts[name] += 1

            node.create_subscription(contract.message_type(t.type), t.name, on_msg, qos_profile(t.qos))
        _discover(rclpy, node)
        counts = dict.fromkeys(counts, 0)
        start = time.monotonic()
        while time.monotonic() - start < listen_s:
            rclpy.spin_once(node, timeout_sec=0.1)
        elapsed = time.monotonic() - start
        seen = []
        for name, types in sorted(node.get_topic_names_and_types()):
            pubs = node.count_publishers(name)
            subs = node.count_subscribers(name) - (1 if name in counts else 0)
            if name in counts and pubs == 0:
                continue  # only our own subscription
            rate = counts[name] / elapsed if name in counts else math.nan
            seen.append(TopicInfo(name, tuple(types), pubs, max(subs, 0), rate))
    finally:
        rclpy.try_shutdown()
    return seen


def _discover(rclpy: Any, node: Any) -> None:
    """Spin until the graph's topics (with their publisher counts) stop changing."""
    t0 = last_change = time.monotonic()
    known: set[tuple[str, int]] = set()
    while time.monotonic() - last_change < DISCOVERY_QUIET_S and time.monotonic() - t0 < DISCOVERY_MAX_S:
        rclpy.spin_once(node, timeout_sec=0.1)
        now = {(name, node.count_publishers(name)) for name, _ in node.get_topic_names_and_types()}
        if now != known:
            known, last_change = now, time.monotonic()
