"""One DDS participant for tests/graph/test_secure.py: publishes or receives the contract's raw S1
topic (scour_msgs/AccelBlock) under whatever FASTRTPS_DEFAULT_PROFILES_FILE it was given, then
prints one JSON line: what it published or received."""

from __future__ import annotations

import json
import sys
import time

import rclpy
from scour_msgs.msg import AccelBlock

from msgs_schema import contract
from scour_ros.runtime import qos_profile

MARKER = 1234.5678  # every sample; its 8 bytes are what the capture looks for


def main() -> None:
    role, seconds = sys.argv[1], float(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node(f"tls_{role}")
    topic = contract.raw("S1")
    got: list[int] = []
    if role == "pub":
        pub = node.create_publisher(AccelBlock, topic.name, qos_profile(topic.qos))
        end, k = time.monotonic() + seconds, 0
        while time.monotonic() < end:
            msg = AccelBlock(sensor_id="S1", pass_id=1, first_index=250 * k, sample_rate_hz=1000.0)
            msg.accel = [MARKER] * 250
            pub.publish(msg)
            k += 1
            rclpy.spin_once(node, timeout_sec=0.1)
        print(json.dumps({"role": role, "published": k}))
    else:
        node.create_subscription(
            AccelBlock, topic.name, lambda m: got.append(int(m.first_index)), qos_profile(topic.qos)
        )
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.1)
        print(json.dumps({"role": role, "received": len(got)}))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
