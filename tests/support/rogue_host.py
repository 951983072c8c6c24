"""A rogue participant for tests/graph/test_net.py: on the lab's subnet with the domain id, it listens to
every sensor topic (raw and noisy) and to the alerts, and publishes fake "scour at pier" alerts
once a second (unsigned and forged), under whatever DDS profile it was given (plain UDP, or TLS
with another CA's certificate). Every second it writes what it got to the JSON file argv[1]."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import rclpy
from scour_msgs.msg import AccelBlock, ScourAlert

from msgs_schema import contract, signing
from scour_ros.runtime import qos_profile, seconds_to_stamp
from tests.support.forge_alert import fake


def main() -> None:
    out, seconds = Path(sys.argv[1]), float(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("scour_locator")
    got = {"sensor_messages": 0, "alerts_heard": 0, "fakes_published": 0, "fake_readers": 0}

    def on_block(_msg: object) -> None:
        got["sensor_messages"] += 1

    def on_alert(msg: ScourAlert) -> None:
        if msg.pass_id < 800:  # not one of its own fakes
            got["alerts_heard"] += 1

    for s in contract.SENSORS:
        for t in (contract.raw(s), contract.sensor(s)):
            node.create_subscription(AccelBlock, t.name, on_block, qos_profile(t.qos))
    node.create_subscription(ScourAlert, contract.ALERTS.name, on_alert, qos_profile(contract.ALERTS.qos))
    pub = node.create_publisher(ScourAlert, contract.ALERTS.name, qos_profile(contract.ALERTS.qos))
    end, k = time.monotonic() + seconds, 0
    next_fake = time.monotonic()
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
        if time.monotonic() >= next_fake:
            msg = fake(800 + k).to_msg(ScourAlert, seconds_to_stamp(float(k)))
            if k % 2:
                msg.signer = "hub"
                msg.signature = signing.sign(msg, signing.new_key(), "hub")
            pub.publish(msg)
            k += 1
            got["fakes_published"] = k
            # readers of its fakes besides its own alert subscription
            got["fake_readers"] = max(got["fake_readers"], pub.get_subscription_count() - 1)
            next_fake += 1.0
            out.write_text(json.dumps(got))
    out.write_text(json.dumps(got))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
