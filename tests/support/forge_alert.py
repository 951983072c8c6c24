"""A rogue process on the locator's own host (valid transport, no locator key) for
tests/graph/test_trust.py: publishes two fake "scour at pier" alerts on /scour/alerts — one unsigned,
one signed by a key of its own under the locator's signer name — once ``readers`` subscribers
have matched, stays long enough for them to be delivered, then prints one JSON line."""

from __future__ import annotations

import json
import sys
import time

import rclpy
from scour_msgs.msg import ScourAlert

from msgs_schema import contract, signing
from msgs_schema.records import Alert
from scour_ros.runtime import qos_profile, seconds_to_stamp


def fake(pass_id: int) -> Alert:
    return Alert(
        pass_id=pass_id,
        supports=["pier"],
        depths_m={"pier": 3.0},
        depth_sigma_m={"pier": 0.1},
        shifts_percent={"M1": -9.0, "M6": -7.0},
        sensors_used=["S1", "S2", "S3", "S4"],
        confidence=0.99,
        stamp=1.0,
    )


def main() -> None:
    readers, signer = int(sys.argv[1]), sys.argv[2]
    rclpy.init()
    node = rclpy.create_node("scour_locator")  # even the locator's name
    pub = node.create_publisher(ScourAlert, contract.ALERTS.name, qos_profile(contract.ALERTS.qos))
    deadline = time.monotonic() + 60
    while pub.get_subscription_count() < readers and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    unsigned = fake(901).to_msg(ScourAlert, seconds_to_stamp(1.0))
    forged = fake(902).to_msg(ScourAlert, seconds_to_stamp(2.0))
    forged.signer = signer
    forged.signature = signing.sign(forged, signing.new_key(), signer)
    for msg in (unsigned, forged):
        pub.publish(msg)
    pub.wait_for_all_acked(rclpy.duration.Duration(seconds=10))
    print(json.dumps({"matched": pub.get_subscription_count(), "published": [901, 902]}), flush=True)
    time.sleep(2)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
