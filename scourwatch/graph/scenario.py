"""A scenario file as the launcher reads it: the world (passes, handed to the simulator), the
sensors' noise and injected faults, and the locator's baseline — every field named in its errors.

The simulator reads only the world's keys itself (:class:`scour_sim_node.world.World`); this
module validates the whole file before anything starts and turns the rest into node parameters.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bridge_model.config import ConfigError, int_field, number_field
from bridge_model.names import SENSOR_NAMES
from scour_sim_node.config import PassSpec, SimulationConfig, read_yaml
from scour_sim_node.world import WORLD_KEYS, World, scenario_bridge
from scourwatch.graph.recording import (
    IMU_KEYS,
    RECORDING_KEYS,
    ImuInput,
    RecordingRun,
    imu_input,
    recording_run,
)
from sensor_nodes.axle import AxleDetectorConfig
from sensor_nodes.faults import FAULT_KEYS, Fault
from sensor_nodes.physics import SENSOR_KEYS, UG, SensorSpec

SCENARIO_KEYS: tuple[str, ...] = (
    *WORLD_KEYS,
    "snr",
    *SENSOR_KEYS,
    "axle_detector",
    "baseline_passes",
    "baseline_windows",
    "faults",
    "recording",
    "imu",
)


def _faults_field(
    raw: Any, n_passes: int, names: tuple[str, ...] = SENSOR_NAMES
) -> dict[str, tuple[dict[str, Any], ...]]:
    """``faults: [{sensor: S2, kind: gap, pass: 3, at_s: 10, duration_s: 1}, …]`` checked field by field."""
    if not isinstance(raw, list):
        raise ConfigError("faults: must be a list like [{sensor: S2, kind: gap, pass: 3}]")
    out: dict[str, list[dict[str, Any]]] = {}
    for i, f in enumerate(raw):
        where = f"faults[{i}]"
        if not isinstance(f, Mapping):
            raise ConfigError(f"{where}: expected a mapping like {{sensor: S2, kind: gap, pass: 3}}")
        unknown = sorted(set(f) - {"sensor", "kind", "pass", *FAULT_KEYS})
        if unknown:
            raise ConfigError(f"{where}.{unknown[0]}: unknown key")
        sensor = f.get("sensor")
        if sensor not in names:
            raise ConfigError(f"{where}.sensor = {sensor!r}: must be one of {', '.join(names)}")
        pass_id = int_field(f.get("pass", 0), f"{where}.pass", minimum=0)
        if pass_id >= n_passes:
            raise ConfigError(f"{where}.pass = {pass_id}: the scenario has passes 0–{n_passes - 1}")
        item: dict[str, Any] = {"kind": f.get("kind"), "pass_id": pass_id}
        item.update({k: f[k] for k in FAULT_KEYS if k in f})
        try:
            Fault(**item)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{where}: {exc}") from None
        out.setdefault(str(sensor), []).append(item)
    return {s: tuple(v) for s, v in out.items()}


def _snr_field(raw: Any, names: tuple[str, ...] = SENSOR_NAMES) -> dict[str, float]:
    """One power SNR for every sensor, or a mapping per sensor (missing sensors: 10)."""
    if isinstance(raw, Mapping):
        bad = sorted(set(raw) - set(names))
        if bad:
            raise ConfigError(f"snr.{bad[0]}: unknown sensor (known: {', '.join(names)})")
        snr = {s: number_field(raw.get(s, 10.0), f"snr.{s}") for s in names}
    else:
        value = number_field(raw, "snr")
        snr = {s: value for s in names}
    for s, v in snr.items():
        if not 0.1 <= v <= 1e6:
            raise ConfigError(f"snr.{s} = {v}: must be between 0.1 and 1e6 (a power ratio)")
    return snr


def _per_sensor(raw: Any, key: str, names: tuple[str, ...], need_all: bool = False) -> dict[str, float]:
    """One number for every sensor, or a mapping per sensor (``need_all``: naming every sensor)."""
    if isinstance(raw, Mapping):
        bad = sorted(set(raw) - set(names))
        if bad:
            raise ConfigError(f"{key}.{bad[0]}: unknown sensor (known: {', '.join(names)})")
        missing = [s for s in names if s not in raw]
        if need_all and missing:
            raise ConfigError(f"{key}.{missing[0]}: missing (give every sensor, or one number for all)")
        return {s: number_field(raw[s], f"{key}.{s}") for s in names if s in raw}
    value = number_field(raw, key)
    return {s: value for s in names}


def _sensor_specs(data: Mapping[str, Any], names: tuple[str, ...] = SENSOR_NAMES) -> dict[str, SensorSpec]:
    """Each sensor's accelerometer (sensor_nodes.physics), checked field by field."""
    if "snr" in data and "noise_density_ug" in data:
        raise ConfigError("snr and noise_density_ug: give one of them (an SNR or a noise density in µg/√Hz)")
    values: dict[str, dict[str, Any]] = {s: {} for s in names}
    for key in SENSOR_KEYS:
        if key in data:
            for s, value in _per_sensor(data[key], key, names, need_all=key == "noise_density_ug").items():
                values[s][key] = value
    out = {}
    for s in names:
        v = values[s]
        if "noise_density_ug" in v and v["noise_density_ug"] <= 0:
            raise ConfigError(f"noise_density_ug.{s} = {v['noise_density_ug']:g}: must be positive, µg/√Hz")
        if "adc_bits" in v:
            if not (float(v["adc_bits"]).is_integer() and 1 <= v["adc_bits"] <= 32):
                raise ConfigError(f"adc_bits.{s} = {v['adc_bits']:g}: must be a whole number of bits, 1–32")
            v["adc_bits"] = int(v["adc_bits"])
        try:
            out[s] = SensorSpec(**v)
        except ValueError as exc:
            text = str(exc)
            name = next((k for k in SENSOR_KEYS if text.startswith(k + " ")), None)
            raise ConfigError(f"{name}.{s}{text[len(name) :]}" if name else f"{s}: {text}") from None
        spec = out[s]
        if spec.adc_step and spec.noise_density_ug and spec.adc_step > spec.white_sigma / 2:
            raise ConfigError(
                f"adc_bits.{s} = {spec.adc_bits}: a step of {spec.adc_step / UG:.3g} µg is more than half "
                f"the noise σ ({spec.white_sigma / UG:.3g} µg): the codes would repeat and read as a clipped "
                "channel — give more bits or a smaller range"
            )
    return out


def _axle_field(raw: Any) -> AxleDetectorConfig | None:
    """``axle_detector: {jitter_s: 0.002, latency_s: 0, miss_rate: 0}`` (``true``: those); absent: off."""
    if raw is None or raw is False:
        return None
    if raw is True:
        return AxleDetectorConfig()
    if not isinstance(raw, Mapping):
        raise ConfigError("axle_detector: expected true or a mapping like {jitter_s: 0.002}")
    keys = ("jitter_s", "latency_s", "miss_rate")
    unknown = sorted(set(raw) - {*keys, "enabled"})
    if unknown:
        raise ConfigError(f"axle_detector.{unknown[0]}: unknown key (known: enabled, {', '.join(keys)})")
    if raw.get("enabled", True) is False:
        return None
    try:
        return AxleDetectorConfig(**{k: number_field(raw[k], f"axle_detector.{k}") for k in keys if k in raw})
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def _real_world(
    data: Mapping[str, Any], base_dir: Path | None, keys: tuple[str, ...], kind: str
) -> tuple[World, tuple[str, ...], int]:
    """Real data's scenario (a recording, Imu drivers): only ``keys``; the world is the bridge
    alone (no passes, nothing simulated); its sensors' names and the baseline's windows."""
    other = sorted(set(data) - set(keys))
    if other:
        raise ConfigError(f"{other[0]}: {kind} takes only {', '.join(keys)} (its sensors are real)")
    bridge_file, design = scenario_bridge(data.get("bridge"), base_dir)
    world = World((), design=design, bridge_file=bridge_file)
    baseline = int_field(data.get("baseline_windows", 20), "baseline_windows", minimum=2)
    return world, tuple(s.name for s in world.sensors), baseline


def _real_sensors(names: tuple[str, ...], rate_hz: float, where: str, why: str = "") -> dict[str, SensorSpec]:
    """Real sensors at their data's rate (their noise, range and ADC are in the samples)."""
    try:
        return {s: SensorSpec(sample_rate_hz=rate_hz) for s in names}
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}{why}") from None


@dataclass(frozen=True)
class Scenario:
    """What ``scourwatch run`` plays through the graph."""

    world: World
    snr: dict[str, float] = field(default_factory=lambda: {s: 10.0 for s in SENSOR_NAMES})
    """Power SNR per sensor (sensor_nodes.noise states the definition)."""
    baseline_passes: int = 3
    faults: dict[str, tuple[dict[str, Any], ...]] = field(default_factory=dict)
    """Injected sensor faults (tests, soaks): sensor → its faults (sensor_nodes.faults.Fault fields)."""
    sensors: dict[str, SensorSpec] = field(default_factory=lambda: {s: SensorSpec() for s in SENSOR_NAMES})
    """Each accelerometer in physical units; its noise density, when set, replaces the SNR."""
    axle_detector: AxleDetectorConfig | None = None
    """The deck-end axle detector (None: off; the sensors date departures from their signals)."""
    recording: RecordingRun | None = None
    """``recording: BAG``: no simulator; the bag's real samples are replayed into the graph."""
    imu: ImuInput | None = None
    """``imu:``: no simulator; the sensors read accelerometer drivers' Imu topics."""

    @property
    def noise_in_density(self) -> bool:
        """Noise given in µg/√Hz (else by the SNR)."""
        return any(spec.noise_density_ug > 0 for spec in self.sensors.values())

    @property
    def passes(self) -> tuple[PassSpec, ...]:
        return self.world.passes

    @property
    def sensor_names(self) -> tuple[str, ...]:
        """The bridge's sensors (its file's, else the paper's S1–S4), left to right as listed."""
        return tuple(s.name for s in self.world.sensors)

    @property
    def bridge_file(self) -> str:
        """The scenario's bridge file, resolved ("": the paper's bridge)."""
        return self.world.bridge_file

    @property
    def stream(self) -> bool:
        """A traffic stream or a recording (no passes): the graph finds its own windows."""
        return self.world.traffic is not None or self.recording is not None or self.imu is not None

    @property
    def seed(self) -> int:
        return self.world.seed

    @property
    def dt(self) -> float:
        return self.world.dt

    @property
    def free_vibration_s(self) -> float:
        return self.world.free_vibration_s

    @property
    def simulation(self) -> SimulationConfig:
        return self.world.simulation

    def faults_json(self, sensor: str) -> str:
        """The sensor node's ``faults`` parameter."""
        return json.dumps(list(self.faults.get(sensor, ())))

    @classmethod
    def from_yaml(cls, path: str | Path) -> Scenario:
        return cls.from_dict(read_yaml(path, "scenario"), Path(path).parent)

    @classmethod
    def from_dict(cls, data: Any, base_dir: Path | None = None) -> Scenario:
        if not isinstance(data, Mapping):
            raise ConfigError("scenario: expected a mapping with a 'passes' list")
        unknown = sorted(set(data) - set(SCENARIO_KEYS))
        if unknown:
            raise ConfigError(
                f"{unknown[0]}: unknown scenario key (known: {', '.join(sorted(SCENARIO_KEYS))})"
            )
        if "recording" in data:
            return cls._of_recording(data, base_dir)
        if "imu" in data:
            return cls._of_imu(data, base_dir)
        world = World.from_scenario(data, base_dir)
        names = tuple(s.name for s in world.sensors)
        snr = _snr_field(data.get("snr", 10.0), names)
        if world.traffic is not None:
            if "baseline_passes" in data:
                raise ConfigError("baseline_passes: a traffic scenario counts baseline_windows (M1 windows)")
            if data.get("faults"):
                raise ConfigError("faults: injected faults name passes; a traffic scenario has none")
            baseline = int_field(data.get("baseline_windows", 20), "baseline_windows", minimum=2)
        else:
            if "baseline_windows" in data:
                raise ConfigError(
                    "baseline_windows: only a traffic scenario has windows (passes: baseline_passes)"
                )
            baseline = int_field(data.get("baseline_passes", 3), "baseline_passes", minimum=2)
        if world.design is not None and "noise_density_ug" not in data:
            raise ConfigError(
                "noise_density_ug: a bridge file's sensors need a noise density, µg/√Hz (an snr is"
                " set against the paper's bridge's reference passes)"
            )
        faults = _faults_field(data.get("faults") or [], len(world.passes), names)
        axles = _axle_field(data.get("axle_detector"))
        return cls(world, snr, baseline, faults, _sensor_specs(data, names), axles)

    @classmethod
    def _of_recording(cls, data: Mapping[str, Any], base_dir: Path | None) -> Scenario:
        world, names, baseline = _real_world(data, base_dir, RECORDING_KEYS, "a recording scenario")
        run = recording_run(data["recording"], base_dir, names)
        specs = _real_sensors(names, run.rate_hz, f"recording: {run.bag}", " (the sensors keep its rate)")
        return cls(world, {}, baseline, {}, specs, None, run)

    @classmethod
    def _of_imu(cls, data: Mapping[str, Any], base_dir: Path | None) -> Scenario:
        world, names, baseline = _real_world(data, base_dir, IMU_KEYS, "an imu scenario")
        imu = imu_input(data["imu"])
        return cls(world, {}, baseline, {}, _real_sensors(names, imu.rate_hz, "imu.rate_hz"), None, None, imu)

    def to_dict(self) -> dict[str, Any]:
        if self.imu is not None:
            return {
                "imu": dataclasses.asdict(self.imu),
                **({"bridge": self.world.bridge_file} if self.world.bridge_file else {}),
                "baseline_windows": self.baseline_passes,
            }
        if self.recording is not None:
            return {
                "recording": str(self.recording.bag),
                **({"bridge": self.world.bridge_file} if self.world.bridge_file else {}),
                "baseline_windows": self.baseline_passes,
            }
        truth = self.world.truth.as_dict()
        return {
            **({"bridge": self.world.bridge_file} if self.world.bridge_file else {}),
            **({"truth": truth} if self.world.truth != type(self.world.truth)() else {}),
            "seed": self.seed,
            "dt": self.dt,
            "free_vibration_s": self.free_vibration_s,
            **({} if self.noise_in_density else {"snr": dict(self.snr)}),
            **{
                key: {s: getattr(spec, key) for s, spec in self.sensors.items()}
                for key in SENSOR_KEYS
                if any(getattr(spec, key) != getattr(SensorSpec(), key) for spec in self.sensors.values())
            },
            **({"axle_detector": dataclasses.asdict(self.axle_detector)} if self.axle_detector else {}),
            **(
                {
                    "baseline_windows": self.baseline_passes,
                    "traffic": self.world.traffic.to_dict(),
                    "scour_schedule": [
                        {"at_s": c.at_s, "scour": {k: v for k, v in c.scour.as_dict().items() if v}}
                        for c in self.world.traffic.scour_schedule
                    ],
                }
                if self.world.traffic is not None
                else {"baseline_passes": self.baseline_passes, "passes": self.world.passes_dicts()}
            ),
            **({"site": self.world.site_dict()} if self.world.site is not None else {}),
            "faults": [
                {"sensor": sensor, **{("pass" if k == "pass_id" else k): v for k, v in f.items()}}
                for sensor, items in self.faults.items()
                for f in items
            ],
        }
