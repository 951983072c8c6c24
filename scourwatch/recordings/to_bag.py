"""A recording → a rosbag2 MCAP bag of the contract's raw topics, as the simulator publishes them:
one stream (pass id 0), blocks aligned on the sample grid across sensors, a /clock tick per block,
stamps from the recording's own time base, and the recording's description in the bag's metadata."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC
from pathlib import Path
from typing import Any

from msgs_schema import contract
from scourwatch.bag.rosbag2 import BagWriter, qos_dict
from scourwatch.bag.schema import full_definition, type_hash
from scourwatch.recordings.assemble import Recording

ACCEL = "scour_msgs/msg/AccelBlock"
BLOCK_S = 0.25
"""Seconds per published block (the simulator's 250 samples at 1 kHz)."""
METADATA_KEY = "recording"
"""The bag's custom_data key holding the recording's description (JSON)."""


@dataclass(frozen=True)
class Written:
    bag: Path
    blocks: int
    """Raw blocks written (all sensors)."""
    samples: int


def describe(rec: Recording) -> dict[str, Any]:
    """What the bag's metadata says of its recording."""
    return {
        "format": rec.fmt,
        "source_files": list(rec.sources),
        "channels": {s: c.name for s, c in rec.channels.items()},
        "units": {s: c.unit for s, c in rec.channels.items()},
        "rate_hz": rec.rate_hz,
        "start": _iso(rec.t0_s) if rec.absolute else f"{rec.t0_s:.9g} s (the files give no date)",
        "duration_s": round(rec.duration_s, 6),
        "gaps": list(rec.notes),
    }


def _iso(t: float) -> str:
    from datetime import datetime

    return datetime.fromtimestamp(t, tz=UTC).isoformat()


def _encoders() -> tuple[Callable[[Any], bytes], Callable[[Any], bytes]]:
    from mcap_ros2._dynamic import serialize_dynamic  # mcap-ros2-support's CDR encoder

    clock = contract.CLOCK_TOPIC.type
    return (
        serialize_dynamic(ACCEL, full_definition(ACCEL))[ACCEL],
        serialize_dynamic(clock, full_definition(clock))[clock],
    )


def _stamp(t: float) -> dict[str, int]:
    ns = round(t * 1e9)
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def write_bag(rec: Recording, out: Path, block_s: float = BLOCK_S, overwrite: bool = False) -> Written:
    """Write ``rec`` to the bag folder ``out``; blocks of every sensor in time order."""
    n = max(1, round(block_s * rec.rate_hz))
    accel, clock = _encoders()
    # Cut each run at the grid's block edges, so every sensor's blocks share stamps.
    blocks: list[tuple[int, int, Any]] = []
    order = {s: k for k, s in enumerate(rec.channels)}
    for s, runs in rec.pieces.items():
        for first, values in runs:
            i = first
            while i < first + values.size:
                end = min((i // n + 1) * n, first + values.size)
                blocks.append((i, order[s], values[i - first : end - first]))
                i = end
    blocks.sort(key=lambda b: (b[0], b[1]))
    writer = BagWriter(out, overwrite=overwrite)
    try:
        for s in rec.channels:
            t = contract.raw(s)
            writer.add_topic(t.name, ACCEL, full_definition(ACCEL), [_qos(t.qos)], type_hash(ACCEL))
        ct = contract.CLOCK_TOPIC
        writer.add_topic(ct.name, ct.type, full_definition(ct.type), [_qos(ct.qos)], type_hash(ct.type))
        sensors = list(rec.channels)
        last_tick = -1
        for i, k, values in blocks:
            stamp = _stamp(rec.t0_s + i / rec.rate_hz)
            ns = stamp["sec"] * 1_000_000_000 + stamp["nanosec"]
            tick = i // n
            if tick != last_tick:  # the world's clock first, as the simulator publishes it
                writer.write(ct.name, clock({"clock": stamp}), ns)
                last_tick = tick
            s = sensors[k]
            msg = {
                "header": {"stamp": stamp, "frame_id": s},
                "sensor_id": s,
                "pass_id": contract.STREAM_PASS_ID,
                "first_index": i,
                "sample_rate_hz": rec.rate_hz,
                "accel": values.tolist(),
                "departure_index": -1,
                "departure_detected_at": -1,
            }
            writer.write(contract.raw(s).name, accel(msg), ns)
        writer.custom_data[METADATA_KEY] = json.dumps(describe(rec))
    finally:
        writer.close()
    return Written(out, len(blocks), sum(v.size for _, _, v in blocks))


def _qos(q: contract.Qos) -> dict[str, Any]:
    return qos_dict(q.reliability, q.durability, q.depth)


def read_description(bag: Path) -> dict[str, Any] | None:
    """The recording's description from a bag's metadata (None: not an imported recording)."""
    import yaml

    meta = yaml.safe_load((Path(bag) / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    text = (meta.get("custom_data") or {}).get(METADATA_KEY)
    return json.loads(text) if text else None
