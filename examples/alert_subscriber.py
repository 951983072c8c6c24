"""A minimal rclpy subscriber to scourwatch's alerts: what a bridge owner's own software needs.

    eval "$(scourwatch env)"            # stay on loopback, on the graph's domain
    python examples/alert_subscriber.py [--count N]

The alerts are transient local (latched): subscribe with the same durability and you get every
alert already published, however late you join. Default QoS (volatile) would get nothing.
"""

from __future__ import annotations

import argparse

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from scour_msgs.msg import ScourAlert

LOCATIONS = {0: "none", 1: "LHS abutment", 2: "pier", 3: "RHS abutment", 4: "several supports"}
ALERTS_QOS = QoSProfile(
    depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--count", type=int, default=0, help="exit after N alerts (0: run until Ctrl-C)")
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node("alert_subscriber")
    seen = 0

    def on_alert(msg: ScourAlert) -> None:
        nonlocal seen
        seen += 1
        depths = ", ".join(f"{s} {d:.2f} m" for s, d in zip(msg.supports, msg.depths_m, strict=True))
        where = LOCATIONS[msg.location]
        print(f"pass {msg.pass_id}: scour at {where} ({depths}), confidence {msg.confidence:.2f}", flush=True)

    node.create_subscription(ScourAlert, "/scour/alerts", on_alert, ALERTS_QOS)
    try:
        while rclpy.ok() and (args.count == 0 or seen < args.count):
            rclpy.spin_once(node, timeout_sec=0.5)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
