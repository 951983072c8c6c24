"""A recording scenario (``recording: BAG``): the graph with no simulator. The bag's raw sensor
topics are replayed into sensor nodes that add nothing to them (the samples are real), and a
stream locator finds its own windows and learns its baseline from the first of them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bridge_model.config import ConfigError
from msgs_schema import contract

RECORDING_KEYS = ("recording", "bridge", "baseline_windows")
"""The keys a recording scenario takes (the world is the recording's; its sensors are real)."""


@dataclass(frozen=True)
class RecordingRun:
    bag: Path
    rate_hz: float
    """The raw topics' sample rate (the sensors keep it)."""
    duration_s: float
    start_s: float = 0.0
    """The bag's first stamp (UNIX seconds for a dated recording)."""


def recording_run(raw: Any, base_dir: Path | None, sensors: tuple[str, ...]) -> RecordingRun:
    """The bag a scenario's ``recording:`` names, checked to carry every sensor's raw topic."""
    from scourwatch.bag.rosbag2 import BagError, info

    if not isinstance(raw, str) or not raw:
        raise ConfigError(f"recording = {raw!r}: must be the path of a bag folder")
    bag = Path(raw)
    if not bag.is_absolute() and base_dir is not None:  # like bridge: from the scenario's folder
        bag = base_dir / bag
    try:
        bag_info = info(bag)
    except BagError as exc:
        raise ConfigError(f"recording: {exc}") from None
    topics = {t.name: t for t in bag_info.topics}
    for s in sensors:
        t = topics.get(contract.raw(s).name)
        if t is None or t.count == 0:
            raise ConfigError(
                f"recording: {bag} has no samples on {contract.raw(s).name} (sensor {s} of the bridge;"
                " import the recording with `scourwatch import … --bridge` for this bridge)"
            )
    return RecordingRun(bag.resolve(), _rate(bag, sensors[0]), bag_info.duration_s, bag_info.start_ns / 1e9)


def _rate(bag: Path, sensor: str) -> float:
    """The raw topics' rate, from the first raw block (an import keeps its recording's rate)."""
    from mcap_ros2.decoder import DecoderFactory

    from scourwatch.bag.rosbag2 import iter_raw

    for _, type_name, data, _, _ in iter_raw(bag, [contract.raw(sensor).name]):
        return float(_decode(DecoderFactory(), bag, type_name, data).sample_rate_hz)
    raise ConfigError(f"recording: {bag} has no raw block")


def _decode(factory: Any, bag: Path, type_name: str, data: bytes) -> Any:
    from mcap.records import Schema

    from scourwatch.bag.schema import full_definition

    schema = Schema(id=1, name=type_name, encoding="ros2msg", data=full_definition(type_name).encode())
    decoder = factory.decoder_for("cdr", schema)
    if decoder is None:
        raise ConfigError(f"recording: {bag}: cannot decode {type_name}")
    return decoder(data)
