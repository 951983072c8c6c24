"""``bag`` (info, check, export, recover) and ``plot``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from scourwatch.cli.common import Parser, UsageError


def cmd_bag(args: argparse.Namespace) -> int:
    from scourwatch.bag import rosbag2

    if args.bag_command == "info":
        print(rosbag2.info(args.bag).text())
        return 0
    if args.bag_command == "check":
        report = rosbag2.check(args.bag)
        print(report.text())
        if not report.ok:
            more = f" (+{len(report.problems) - 1} more)" if len(report.problems) > 1 else ""
            print(f"scourwatch: bag check: {report.problems[0]}{more}", file=sys.stderr)
        return 0 if report.ok else 1
    if args.bag_command == "export":
        rows = rosbag2.export_csv(args.bag, args.topic, args.csv)
        print(f"wrote {rows} rows of {args.topic} to {args.csv}")
        return 0
    if args.bag_command == "recover":
        out, kept = rosbag2.recover(args.bag, args.out)
        print(f"recovered {kept} messages into {out}")
        return 0
    raise UsageError(f"bag: unknown command {args.bag_command!r}")


def cmd_plot(args: argparse.Namespace) -> int:
    from scourwatch.bag.plots import plot_bag

    for path in plot_bag(Path(args.bag), Path(args.out)):
        print(f"wrote {path}")
    return 0


def add_bag(sub: Any) -> None:
    p = sub.add_parser("bag", help="inspect, check, export or recover a recorded bag")
    bag_sub = p.add_subparsers(dest="bag_command", required=True, parser_class=Parser)
    b = bag_sub.add_parser("info", help="topics, types, counts, duration, size (like ros2 bag info)")
    b.add_argument("bag")
    b = bag_sub.add_parser("check", help="CRCs, summary, index, readable to the end; exit 1 on a problem")
    b.add_argument("bag")
    b = bag_sub.add_parser("export", help="one topic to CSV (a row per sample for acceleration blocks)")
    b.add_argument("bag")
    b.add_argument("--topic", required=True)
    b.add_argument("--csv", required=True, metavar="FILE")
    b = bag_sub.add_parser("recover", help="write a valid bag of every complete chunk of a damaged one")
    b.add_argument("bag")
    b.add_argument("--out", help="the recovered bag (default BAG_recovered)")
    p.set_defaults(func=cmd_bag)


def add_plot(sub: Any) -> None:
    p = sub.add_parser("plot", help="spectra of each free-vibration window and the frequency-shift chart")
    p.add_argument("bag")
    p.add_argument("--out", required=True, metavar="DIR")
    p.set_defaults(func=cmd_plot)
