"""scour-replay: publish a bag's stored CDR bytes in log-time order, timing scaled by ``rate``.

``scour-replay BAG [--rate R] [--topics T ...] [--start S] [--end S] [--loop] [--clock]``.
Start and end are seconds from the bag's first message. Asked to (``--subscribers N``), it first
waits up to ``--wait S`` for N subscribers on every replayed topic, so a replay into fresh nodes
loses nothing; otherwise it starts at once. Progress is logged every tenth of the messages, and a
last line says what was replayed.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import yaml
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from msgs_schema import contract
from scour_ros.flow import FlowGate, read_report
from scour_ros.node_base import ScourNode
from scour_ros.runtime import qos_profile, rclpy_spin_once, spin_node
from scourwatch.bag.rosbag2 import BagError, info, iter_raw


def _profile(qos: list[dict[str, Any]] | str | None) -> QoSProfile:
    items = yaml.safe_load(qos) if isinstance(qos, str) else qos
    q = (items or [{}])[0]
    return QoSProfile(
        depth=max(int(q.get("depth", 1000)), 1000),
        reliability=ReliabilityPolicy.BEST_EFFORT
        if str(q.get("reliability", "reliable")) == "best_effort"
        else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL
        if str(q.get("durability", "volatile")) == "transient_local"
        else DurabilityPolicy.VOLATILE,
    )


class Replayer(ScourNode):
    def __init__(self, options: argparse.Namespace) -> None:
        super().__init__("scour_replay")
        self.opt = options

    def configure(self) -> None:
        """Lifecycle configure: the bag read, its topics' publishers opened."""
        options = self.opt
        self.bag = Path(options.bag)
        self.info = info(self.bag)
        meta = yaml.safe_load((self.bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        qos = {
            t["topic_metadata"]["name"]: t["topic_metadata"].get("offered_qos_profiles")
            for t in meta["topics_with_message_count"]
        }
        wanted = set(options.topics) if options.topics else {t.name for t in self.info.topics}
        unknown = sorted(wanted - {t.name for t in self.info.topics})
        if unknown:
            raise BagError(f"{self.bag}: no topic {unknown[0]}")
        if options.clock and contract.CLOCK_TOPIC.name in {t.name for t in self.info.topics}:
            wanted.add(contract.CLOCK_TOPIC.name)
        self.topics = sorted(wanted)
        self.gate = FlowGate(max_lag_blocks=options.max_lag)
        self.create_subscription(
            contract.message_type(contract.FLOW.type),
            contract.FLOW.name,
            self._on_flow,
            qos_profile(contract.FLOW.qos),
        )
        self.pubs: dict[str, Any] = {}
        for t in self.info.topics:
            if t.name in wanted:
                self.pubs[t.name] = self.create_publisher(
                    contract.message_type(t.type), t.name, _profile(qos.get(t.name))
                )

    def _on_flow(self, msg: Any) -> None:
        for node, life, taken in read_report(msg):
            self.gate.report(node, life, taken, self.published)

    def _wait_for_subscribers(self) -> None:
        need = self.opt.subscribers
        if need <= 0:
            return
        self.get_logger().info(f"waiting for {need} subscriber(s) on each of {len(self.pubs)} topics")
        t0 = time.monotonic()
        while any(self.graph_readers(t) < need for t in self.pubs):
            if time.monotonic() - t0 > self.opt.wait:
                missing = next(t for t in self.pubs if self.graph_readers(t) < need)
                self.get_logger().warning(
                    f"no subscriber on {missing} after {self.opt.wait:g} s; replaying anyway"
                )
                break
            time.sleep(0.05)
        left = max(0.0, self.opt.wait - (time.monotonic() - t0))
        waiting = self.wait_until_consumers_ready(
            self.pubs, lambda: {node for node, _ in self.gate.lives}, left
        )
        if waiting:
            self.get_logger().warning(f"replaying without {', '.join(waiting)} ready")
        time.sleep(0.3)

    def run(self) -> int:
        self._wait_for_subscribers()
        start_ns = self.info.start_ns + int(self.opt.start * 1e9)
        end_ns = self.info.start_ns + int(self.opt.end * 1e9) if self.opt.end is not None else None
        total = sum(t.count for t in self.info.topics if t.name in self.pubs)
        log = self.get_logger()
        while True:
            wall0 = time.monotonic()
            first: int | None = None
            last = 0
            n = 0
            step = max(1, total // 10)
            for topic, _, data, log_ns, _ in iter_raw(self.bag, self.topics):
                if log_ns < start_ns or (end_ns is not None and log_ns > end_ns):
                    continue
                first = log_ns if first is None else first
                last = log_ns
                if self.opt.rate > 0:
                    due = (log_ns - first) / 1e9 / self.opt.rate - (time.monotonic() - wall0)
                    if due > 0:
                        time.sleep(due)
                rclpy_spin_once(self, 0.0)
                while self.gate.must_wait(self.published):  # back-pressure (scour_ros.flow)
                    rclpy_spin_once(self, 0.005)
                self.publish(self.pubs[topic], data)
                n += 1
                if n % step == 0 and n < total:
                    log.info(
                        f"replayed {n}/{total} messages ({100 * n / total:.0f} %),"
                        f" {(log_ns - first) / 1e9:.1f} s of the bag"
                    )
            span = (last - first) / 1e9 if first is not None else 0.0
            log.info(
                f"replayed {n} messages on {len(self.pubs)} topics from {self.bag}: {span:.1f} s of the bag "
                f"in {time.monotonic() - wall0:.1f} s"
            )
            if not self.opt.loop:
                break
        if not self.wait_for_delivery(list(self.pubs.values())):
            log.warning("some subscribers did not acknowledge every message within 30 s")
        return 0


def parse_args(argv: list[str]) -> tuple[argparse.Namespace, list[str]]:
    ap = argparse.ArgumentParser(prog="scour-replay", description="replay a scourwatch bag")
    ap.add_argument("bag")
    ap.add_argument(
        "--rate", type=float, default=1.0, help="time scale (2 = twice as fast; 0 = as fast as possible)"
    )
    ap.add_argument("--topics", nargs="+", help="only these topics")
    ap.add_argument("--start", type=float, default=0.0, help="seconds from the bag's start")
    ap.add_argument("--end", type=float, help="seconds from the bag's start")
    ap.add_argument("--loop", action="store_true")
    ap.add_argument("--clock", action="store_true", help="also publish /clock from the bag")
    ap.add_argument(
        "--subscribers",
        type=int,
        default=0,
        help="first wait for this many subscribers on every topic (default 0: start at once)",
    )
    ap.add_argument("--wait", type=float, default=30.0, help="…for at most this long, s (default 30)")
    ap.add_argument(
        "--max-lag",
        type=int,
        default=1000,
        help="hold while a consumer is this many blocks behind (default 1000)",
    )
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        ours, ros = argv[:i], argv[i:]
    else:
        ours, ros = argv, []
    opts = ap.parse_args(ours)
    if opts.rate < 0:
        ap.error(f"--rate {opts.rate}: must be ≥ 0")
    return opts, ros


def main(args: Any = None) -> int:
    argv = list(sys.argv[1:] if args is None else args)
    opts, ros = parse_args(argv)
    try:
        info(opts.bag)
    except BagError as exc:
        print(f"scour-replay: error: {exc}", file=sys.stderr)
        return 2
    return spin_node(lambda: Replayer(opts), [sys.argv[0], *ros], spin=False)


if __name__ == "__main__":
    sys.exit(main())
