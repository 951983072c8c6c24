"""Scenarios of real data: the graph with no simulator, a stream locator finding its own windows
and learning its baseline from the first of them.

- ``recording: BAG``: the bag's raw sensor topics are replayed into sensor nodes that add nothing
  to them (the samples are real);
- ``imu: {...}``: the sensor nodes read accelerometer drivers' ``sensor_msgs/Imu`` topics (the
  drivers are started apart: hardware, or ``examples/imu_driver.py``)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bridge_model.config import ConfigError
from msgs_schema import contract

RECORDING_KEYS = ("recording", "bridge", "baseline_windows")
"""The keys a recording scenario takes (the world is the recording's; its sensors are real)."""
IMU_KEYS = ("imu", "bridge", "baseline_windows")
IMU_FIELDS = ("topic", "axis", "rate_hz", "qos", "rate_tolerance", "end_after_quiet_s")


@dataclass(frozen=True)
class ImuInput:
    """``imu:``: where the drivers publish and how the sensor nodes read them."""

    rate_hz: float
    """The drivers' nominal rate (the sensors' grid)."""
    topic: str = "/imu/{sensor}/data"
    """Each sensor's Imu topic; ``{sensor}`` is its name."""
    axis: str = "x"
    qos: str = "sensor_data"
    rate_tolerance: float = 0.01
    end_after_quiet_s: float = 0.0
    """End the run once the locator has heard nothing new for this long (0: run until stopped)."""

    def topic_of(self, sensor: str) -> str:
        return self.topic.replace("{sensor}", sensor)


def imu_input(raw: Any) -> ImuInput:
    """``imu:`` checked field by field."""
    from bridge_model.config import number_field

    if not isinstance(raw, dict):
        raise ConfigError(
            "imu: expected a mapping (rate_hz, topic, axis, qos, rate_tolerance, end_after_quiet_s)"
        )
    unknown = sorted(set(raw) - set(IMU_FIELDS))
    if unknown:
        raise ConfigError(f"imu.{unknown[0]}: unknown key (known: {', '.join(IMU_FIELDS)})")
    if "rate_hz" not in raw:
        raise ConfigError("imu.rate_hz: the drivers' nominal sample rate, Hz, is needed")
    imu = ImuInput(
        number_field(raw["rate_hz"], "imu.rate_hz"),
        str(raw.get("topic", ImuInput.topic)),
        str(raw.get("axis", "x")),
        str(raw.get("qos", "sensor_data")),
        number_field(raw.get("rate_tolerance", 0.01), "imu.rate_tolerance"),
        number_field(raw.get("end_after_quiet_s", 0.0), "imu.end_after_quiet_s"),
    )
    if imu.axis not in ("x", "y", "z"):
        raise ConfigError(f"imu.axis = {imu.axis!r}: choose x, y or z (the axis along the bridge)")
    if imu.qos not in ("sensor_data", "reliable"):
        raise ConfigError(f"imu.qos = {imu.qos!r}: choose sensor_data or reliable")
    if not 1e-4 <= imu.rate_tolerance <= 0.5:
        raise ConfigError(f"imu.rate_tolerance = {imu.rate_tolerance}: must be in [0.0001, 0.5]")
    if imu.end_after_quiet_s < 0:
        raise ConfigError(f"imu.end_after_quiet_s = {imu.end_after_quiet_s}: must be ≥ 0")
    if not imu.topic.startswith("/"):
        raise ConfigError(f"imu.topic = {imu.topic!r}: must be an absolute topic name")
    return imu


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
