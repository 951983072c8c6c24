"""``import``: a field recording (CSV, miniSEED, UFF 58, TDMS) → a bag of the contract's raw topics."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from scourwatch.cli.common import UsageError


def _mapping(items: list[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items:
        channel, eq, sensor = item.rpartition("=")
        if not eq or not channel or not sensor:
            raise UsageError(f"--map {item}: expected CHANNEL=SENSOR (e.g. --map ch0=S1)")
        if channel in out:
            raise UsageError(f"--map {item}: channel {channel!r} mapped twice")
        out[channel] = sensor
    return out


def cmd_import(args: argparse.Namespace) -> int:
    from bridge_model.bridge_file import sensor_names
    from scourwatch.recordings.assemble import recording_of
    from scourwatch.recordings.formats import read_channels
    from scourwatch.recordings.to_bag import describe, write_bag

    mapping = _mapping(args.map or [])
    sensors = sensor_names(args.bridge or "")
    paths = [Path(p) for p in args.paths]
    print(f"import: reading {len(paths)} {args.format} file(s) …", file=sys.stderr)
    rec = recording_of(args.format, read_channels(args.format, paths, args.units), sensors, mapping)
    for note in rec.notes:
        print(f"import: {note}", file=sys.stderr)
    written = write_bag(rec, Path(args.out), overwrite=args.overwrite)
    d = describe(rec)
    channels = ", ".join(f"{s} ← {c} [{d['units'][s]}]" for s, c in d["channels"].items())
    gaps = f", {len(rec.notes)} gap(s)" if rec.notes else ", no gaps"
    print(
        f"imported {channels}: {rec.rate_hz:g} Hz, {rec.duration_s:.1f} s from {d['start']}{gaps}"
        f" → {written.bag} ({written.blocks} blocks)"
    )
    return 0


def add_import(sub: Any) -> None:
    from scourwatch.recordings.channels import UNIT_CHOICES
    from scourwatch.recordings.formats import FORMATS

    p = sub.add_parser(
        "import",
        help="a field recording (CSV, miniSEED, UFF 58, TDMS) → a bag of the raw sensor topics",
        description="Write a rosbag2 MCAP bag of the bridge's raw sensor topics from a recording, its"
        " own rate and time base kept, the recording described in the bag's metadata. A channel named"
        " like a sensor of the bridge maps to it; others need --map.",
    )
    p.add_argument("format", choices=list(FORMATS), help="the files' format")
    p.add_argument("paths", nargs="+", metavar="PATH", help="the recording's files (one recording)")
    p.add_argument("--out", required=True, metavar="BAG", help="the bag folder to write")
    p.add_argument("--map", action="append", metavar="CHANNEL=SENSOR", help="map a channel to a sensor")
    p.add_argument("--units", choices=UNIT_CHOICES, help="the samples' units (default: what the file states)")
    p.add_argument(
        "--bridge", metavar="FILE", help="the bridge file whose sensors these are (default: the paper's)"
    )
    p.add_argument("--overwrite", action="store_true", help="replace the bag folder's contents")
    p.set_defaults(func=cmd_import)
