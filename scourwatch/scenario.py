"""A scenario file as the launcher reads it: the world (passes, handed to the simulator), the
sensors' noise and injected faults, and the locator's baseline — every field named in its errors.

The simulator reads only the world's keys itself (:class:`scour_sim_node.config.World`); this
module validates the whole file before anything starts and turns the rest into node parameters.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bridge_model.config import ConfigError, int_field, number_field
from bridge_model.names import SENSOR_NAMES
from scour_sim_node.config import WORLD_KEYS, PassSpec, SimulationConfig, World, read_yaml
from sensor_nodes.faults import FAULT_KEYS, Fault

SCENARIO_KEYS: tuple[str, ...] = (*WORLD_KEYS, "snr", "baseline_passes", "faults")


def _faults_field(raw: Any, n_passes: int) -> dict[str, tuple[dict[str, Any], ...]]:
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
        if sensor not in SENSOR_NAMES:
            raise ConfigError(f"{where}.sensor = {sensor!r}: must be one of {', '.join(SENSOR_NAMES)}")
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


def _snr_field(raw: Any) -> dict[str, float]:
    """One power SNR for every sensor, or a mapping per sensor (missing sensors: 10)."""
    if isinstance(raw, Mapping):
        bad = sorted(set(raw) - set(SENSOR_NAMES))
        if bad:
            raise ConfigError(f"snr.{bad[0]}: unknown sensor (known: {', '.join(SENSOR_NAMES)})")
        snr = {s: number_field(raw.get(s, 10.0), f"snr.{s}") for s in SENSOR_NAMES}
    else:
        value = number_field(raw, "snr")
        snr = {s: value for s in SENSOR_NAMES}
    for s, v in snr.items():
        if not 0.1 <= v <= 1e6:
            raise ConfigError(f"snr.{s} = {v}: must be between 0.1 and 1e6 (a power ratio)")
    return snr


@dataclass(frozen=True)
class Scenario:
    """What ``scourwatch run`` plays through the graph."""

    world: World
    snr: dict[str, float] = field(default_factory=lambda: {s: 10.0 for s in SENSOR_NAMES})
    """Power SNR per sensor (sensor_nodes.noise states the definition)."""
    baseline_passes: int = 3
    faults: dict[str, tuple[dict[str, Any], ...]] = field(default_factory=dict)
    """Injected sensor faults (tests, soaks): sensor → its faults (sensor_nodes.faults.Fault fields)."""

    @property
    def passes(self) -> tuple[PassSpec, ...]:
        return self.world.passes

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
        return cls.from_dict(read_yaml(path, "scenario"))

    @classmethod
    def from_dict(cls, data: Any) -> Scenario:
        if not isinstance(data, Mapping):
            raise ConfigError("scenario: expected a mapping with a 'passes' list")
        unknown = sorted(set(data) - set(SCENARIO_KEYS))
        if unknown:
            raise ConfigError(
                f"{unknown[0]}: unknown scenario key (known: {', '.join(sorted(SCENARIO_KEYS))})"
            )
        baseline = int_field(data.get("baseline_passes", 3), "baseline_passes", minimum=2)
        snr = _snr_field(data.get("snr", 10.0))
        world = World.from_scenario(data)
        faults = _faults_field(data.get("faults") or [], len(world.passes))
        return cls(world, snr, baseline, faults)

    def to_dict(self) -> dict[str, Any]:
        truth = self.world.truth.as_dict()
        return {
            **({"truth": truth} if self.world.truth != type(self.world.truth)() else {}),
            "seed": self.seed,
            "dt": self.dt,
            "free_vibration_s": self.free_vibration_s,
            "snr": dict(self.snr),
            "baseline_passes": self.baseline_passes,
            "passes": self.world.passes_dicts(),
            "faults": [
                {"sensor": sensor, **{("pass" if k == "pass_id" else k): v for k, v in f.items()}}
                for sensor, items in self.faults.items()
                for f in items
            ],
        }
