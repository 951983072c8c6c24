"""An example accelerometer driver: replays a recording as ``sensor_msgs/Imu``, one message per
sample at the recording's rate, so the hardware path can be seen working without hardware.

    eval "$(scourwatch env)"                       # stay on loopback, on the graph's domain
    scourwatch import csv day1.csv --out bags/day1 --units g
    scourwatch run --scenario imu.yaml &           # imu: {rate_hz: 200}: sensors read /imu/Sx/data
    python examples/imu_driver.py bags/day1 [--speed 5] [--qos reliable]

Each sensor's raw topic in the bag becomes ``/imu/<sensor>/data`` (``--topic`` changes the
pattern), its samples on ``linear_acceleration.x`` in m/s², stamped with the recording's own times
(REP 145: orientation and angular velocity absent, covariance element 0 = −1; the acceleration's
covariance unknown, all zeros). ``--speed`` paces it faster than real time (stamps unchanged).
What a real driver gets wrong, to try the sensor node's diagnostics: ``--drift 0.02`` (its clock
runs 2 % fast), ``--back-at S`` (one stamp 0.1 s back, S s in), ``--repeat-at S`` (one stamp
repeated).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Imu

from scour_ros.runtime import seconds_to_stamp
from scourwatch.bag.rosbag2 import decoded, info


def samples_of(bag: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each sensor's (stamps, accelerations) from the bag's raw topics."""
    raw = [t.name for t in info(bag).topics if t.name.startswith("/bridge/raw/") and t.name.count("/") == 3]
    out: dict[str, tuple[list[np.ndarray], list[np.ndarray]]] = {}
    for topic, msg in decoded(bag, raw):
        t0 = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        a = np.asarray(msg.accel, dtype=np.float64)
        stamps, values = out.setdefault(topic.rsplit("/", 1)[1], ([], []))
        stamps.append(t0 + np.arange(a.size) / msg.sample_rate_hz)
        values.append(a)
    return {s: (np.concatenate(t), np.concatenate(v)) for s, (t, v) in out.items()}


def with_faults(t: np.ndarray, args: argparse.Namespace) -> np.ndarray:
    t = t.copy()
    if args.drift:
        t = t[0] + (t - t[0]) / (1.0 + args.drift)  # a fast clock: its samples come closer together
    for at, shift in ((args.back_at, -0.1), (args.repeat_at, None)):
        if at is not None:
            k = int(np.searchsorted(t, t[0] + at))
            t[k] = t[k - 1] if shift is None else t[k] + shift
    return t


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("bag", help="a bag of the raw sensor topics (scourwatch import)")
    p.add_argument("--topic", default="/imu/{sensor}/data", help="each sensor's Imu topic")
    p.add_argument("--speed", type=float, default=1.0, help="× real time (stamps unchanged)")
    p.add_argument("--qos", choices=("sensor_data", "reliable"), default="sensor_data")
    p.add_argument("--wait", type=float, default=60.0, help="wait this long for a reader on every topic")
    p.add_argument("--drift", type=float, default=0.0, help="the driver's clock runs this fraction fast")
    p.add_argument("--back-at", type=float, help="one stamp 0.1 s back, this many seconds in")
    p.add_argument("--repeat-at", type=float, help="one stamp repeated, this many seconds in")
    args = p.parse_args()
    data = samples_of(args.bag)
    if not data:
        print(f"imu_driver: {args.bag} has no raw sensor topic", file=sys.stderr)
        return 2
    rclpy.init()
    node = rclpy.create_node("imu_driver")
    qos = QoSProfile(
        depth=5000,
        reliability=ReliabilityPolicy.RELIABLE
        if args.qos == "reliable"
        else qos_profile_sensor_data.reliability,
    )
    pubs = {s: node.create_publisher(Imu, args.topic.replace("{sensor}", s), qos) for s in data}
    deadline = time.monotonic() + args.wait
    while any(pub.get_subscription_count() == 0 for pub in pubs.values()) and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    stamps = {s: with_faults(t, args) for s, (t, _) in data.items()}
    order = sorted((float(data[s][0][k]), s, k) for s in data for k in range(data[s][0].size))
    msg = Imu()
    msg.orientation_covariance[0] = -1.0
    msg.angular_velocity_covariance[0] = -1.0
    t_first, wall0 = order[0][0], time.monotonic()
    for n, (t, s, k) in enumerate(order):
        due = (t - t_first) / args.speed - (time.monotonic() - wall0)
        if due > 0.002:
            time.sleep(due)
        msg.header.stamp = seconds_to_stamp(float(stamps[s][k]))
        msg.header.frame_id = s
        msg.linear_acceleration.x = float(data[s][1][k])
        pubs[s].publish(msg)
        if n % 20000 == 0:
            node.get_logger().info(f"{n}/{len(order)} samples, {t - t_first:.1f} s of the recording")
    node.get_logger().info(f"published {len(order)} samples on {len(pubs)} topics")
    time.sleep(1.0)  # let the last samples leave
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
