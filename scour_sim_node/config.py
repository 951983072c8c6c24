"""Typed configuration of the simulated world (SPEC §3): truck, road, time integration, passes.

The bridge itself is :mod:`bridge_model.config` (shared with the locator); this module holds what
only the simulator knows: the vehicle, the road, how a pass is integrated, and the passes a
scenario plays (:class:`World`, the world's part of a scenario file; the rest of the file — noise,
faults, baseline — is read on the launcher's side, :mod:`scourwatch.graph.scenario`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import yaml

from bridge_model.config import (
    DEFAULT_SENSORS,
    BridgeConfig,
    ConfigError,
    ScourState,
    SensorSpec,
    SupportDepths,
    int_field,
    number_field,
    positive,
)
from bridge_model.names import SUPPORTS

# --------------------------------------------------------------------------------------------
# Vehicle, road and time integration (SPEC §3)


@dataclass(frozen=True)
class VehicleConfig:
    """Sprung two-axle truck of the paper's Table 2 (4 DOF: bounce, pitch, two axle hops)."""

    body_mass_kg: float = 13_300.0
    pitch_inertia_kgm2: float = 41_008.0
    front_axle_mass_kg: float = 700.0
    rear_axle_mass_kg: float = 1_100.0
    front_to_cg_m: float = 3.66
    """Distance from the body centre of mass forward to the front axle, S1."""
    rear_to_cg_m: float = 1.84
    """Distance from the body centre of mass back to the rear axle, S2."""
    front_suspension_N_per_m: float = 400e3
    rear_suspension_N_per_m: float = 1000e3
    front_damping_Ns_per_m: float = 10e3
    rear_damping_Ns_per_m: float = 10e3
    front_tyre_N_per_m: float = 1750e3
    rear_tyre_N_per_m: float = 3500e3

    def __post_init__(self) -> None:
        positive(self, *(f.name for f in fields(self)))

    @property
    def wheelbase_m(self) -> float:
        return self.front_to_cg_m + self.rear_to_cg_m

    def scaled(self, mass_factor: float) -> VehicleConfig:
        """The same truck with every mass and inertia times ``mass_factor`` (a loaded / light truck)."""
        if not (math.isfinite(mass_factor) and mass_factor > 0):
            raise ConfigError(f"mass_factor = {mass_factor}: must be positive")
        return dataclasses.replace(
            self,
            body_mass_kg=self.body_mass_kg * mass_factor,
            pitch_inertia_kgm2=self.pitch_inertia_kgm2 * mass_factor,
            front_axle_mass_kg=self.front_axle_mass_kg * mass_factor,
            rear_axle_mass_kg=self.rear_axle_mass_kg * mass_factor,
        )


ROAD_CLASSES: tuple[str, ...] = ("A", "B", "C", "D", "E")


@dataclass(frozen=True)
class RoadConfig:
    """ISO 8608 random road profile parameters."""

    gd_n0_class_a: float = 16e-6
    """Displacement PSD Gd(n0) of class A, m³ (geometric mean of the class); ×4 per class up."""
    n0_cycles_per_m: float = 0.1
    waviness: float = 2.0
    sample_spacing_m: float = 0.05
    """Spacing of the generated profile; it resolves wavelengths down to 2× this."""
    n_min_cycles_per_m: float = 0.01
    """Longest wavelength kept, as a spatial frequency (ISO 8608 range starts at 0.011)."""

    def __post_init__(self) -> None:
        positive(
            self, "gd_n0_class_a", "n0_cycles_per_m", "waviness", "sample_spacing_m", "n_min_cycles_per_m"
        )

    def gd_n0(self, road_class: str) -> float:
        """Gd(n0) of an ISO class, m³; 'smooth' is a perfectly flat road."""
        if road_class == "smooth":
            return 0.0
        if road_class not in ROAD_CLASSES:
            raise ConfigError(f"road class {road_class!r}: choose one of {', '.join(ROAD_CLASSES)} or smooth")
        return self.gd_n0_class_a * 4.0 ** ROAD_CLASSES.index(road_class)


INTEGRATORS: tuple[str, ...] = ("wilson", "newmark")


@dataclass(frozen=True)
class SimulationConfig:
    """Time integration and vehicle–bridge coupling settings for a pass."""

    dt: float = 0.001
    """Integration step, s; the sensors sample at 1/dt."""
    theta: float = 1.4
    """Wilson-θ parameter (≥ 1.37 for unconditional stability)."""
    integrator: str = "wilson"
    """'wilson' (Wilson-θ) or 'newmark' (average acceleration, the cross-check)."""
    approach_m: float = 100.0
    """The front axle starts this far before the bridge."""
    free_vibration_s: float = 32.0
    """Free vibration simulated after the rear axle leaves the deck, s."""
    vbi_tolerance: float = 0.01
    """Converged when the largest change of deck displacement is below this share of the largest."""
    vbi_max_iterations: int = 50
    sensors: tuple[SensorSpec, ...] = DEFAULT_SENSORS

    def __post_init__(self) -> None:
        if not (math.isfinite(self.dt) and 1e-5 <= self.dt <= 0.02):
            raise ConfigError(f"dt = {self.dt}: must be between 1e-5 and 0.02 s")
        if self.integrator not in INTEGRATORS:
            raise ConfigError(f"integrator = {self.integrator!r}: choose one of {', '.join(INTEGRATORS)}")
        if self.integrator == "wilson" and not 1.37 <= self.theta <= 2.0:
            raise ConfigError(f"theta = {self.theta}: Wilson-θ needs 1.37 ≤ θ ≤ 2 to be stable")
        if not (math.isfinite(self.approach_m) and self.approach_m >= 0):
            raise ConfigError(f"approach_m = {self.approach_m}: must be ≥ 0")
        if not (math.isfinite(self.free_vibration_s) and self.free_vibration_s >= 0):
            raise ConfigError(f"free_vibration_s = {self.free_vibration_s}: must be ≥ 0")
        if not 0 < self.vbi_tolerance < 1:
            raise ConfigError(f"vbi_tolerance = {self.vbi_tolerance}: must be between 0 and 1")
        if self.vbi_max_iterations < 1:
            raise ConfigError(f"vbi_max_iterations = {self.vbi_max_iterations}: must be ≥ 1")
        names = [s.name for s in self.sensors]
        if len(set(names)) != len(names) or not names:
            raise ConfigError(f"sensors {names}: need at least one, with unique names")


DIRECTIONS = ("left_to_right", "right_to_left")


@dataclass(frozen=True)
class PassSpec:
    """One vehicle crossing: its speed, road, seed and the scour state in force."""

    speed_kmh: float = 30.0
    road_class: str = "A"
    seed: int = 0
    scour: ScourState | SupportDepths = field(default_factory=ScourState)
    """The paper's ``ScourState``, or ``SupportDepths`` (support → depth, m) on any bridge."""
    mass_factor: float = 1.0
    """Every truck mass and inertia times this (truck loading)."""
    day: float | None = None
    """When the pass comes, days since the start of the scenario's site (sim time); None without
    a site (passes then follow one another)."""
    direction: str = "left_to_right"
    """Which way the truck crosses: ``left_to_right`` (from the first support to the last, the
    paper's) or ``right_to_left``. A support's local mode rings after the departure only if the
    truck left near it: the modes of the supports it crossed first (ζ ≈ 4 %) have died away by
    then (docs/model.md, "Both directions")."""

    def __post_init__(self) -> None:
        if self.direction not in DIRECTIONS:
            raise ConfigError(f"direction = {self.direction!r}: choose {' or '.join(DIRECTIONS)}")
        if isinstance(self.speed_kmh, bool) or not isinstance(self.speed_kmh, (int, float)):
            raise ConfigError(f"speed_kmh = {self.speed_kmh!r}: must be a number")
        if not (math.isfinite(self.speed_kmh) and 1.0 <= self.speed_kmh <= 200.0):
            raise ConfigError(f"speed_kmh = {self.speed_kmh}: must be between 1 and 200 km/h")
        if self.road_class != "smooth" and self.road_class not in ROAD_CLASSES:
            raise ConfigError(
                f"road_class = {self.road_class!r}: choose one of {', '.join(ROAD_CLASSES)} or smooth"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"seed = {self.seed!r}: must be a non-negative integer")
        if not (math.isfinite(self.mass_factor) and 0.1 <= self.mass_factor <= 10):
            raise ConfigError(f"mass_factor = {self.mass_factor}: must be between 0.1 and 10")
        if self.day is not None and not (math.isfinite(self.day) and self.day >= 0):
            raise ConfigError(f"day = {self.day}: must be ≥ 0 (days since the site's start)")

    @property
    def speed_m_per_s(self) -> float:
        return self.speed_kmh / 3.6

    @property
    def reversed(self) -> bool:
        return self.direction == "right_to_left"


# --------------------------------------------------------------------------------------------
# The world's part of a scenario: the passes and how they are integrated

PASS_KEYS: tuple[str, ...] = ("speed_kmh", "road_class", "scour", "seed", "mass_factor", "day", "direction")


def parse_scour(raw: Any, where: str, design: BridgeConfig | None = None) -> ScourState | SupportDepths:
    """A scenario's ``scour: {support: depth_m}`` (absent or empty: none), every bad field named;
    ``design``: a bridge file's bridge, whose supports the names must be (default the paper's)."""
    raw = raw or {}
    layout = design.bridge if design is not None else None
    names = layout.names if layout is not None else SUPPORTS
    if not isinstance(raw, Mapping):
        raise ConfigError(f"{where}.scour: expected a mapping like {{{names[len(names) // 2]}: 5.0}}")
    bad = sorted(set(raw) - set(names), key=str)
    if bad:
        raise ConfigError(f"{where}.scour.{bad[0]}: unknown support (the bridge's: {', '.join(names)})")
    try:
        depths = {k: number_field(v, f"{where}.scour.{k}") for k, v in raw.items()}
        scour = SupportDepths(depths) if layout is not None else ScourState(**depths)
        scour.validate_for(design if design is not None else BridgeConfig())
    except ConfigError as exc:
        msg = str(exc)
        raise ConfigError(msg if msg.startswith(where) else f"{where}: {msg}") from None
    return scour


def parse_pass(p: Any, where: str, default_seed: int, design: BridgeConfig | None = None) -> PassSpec:
    """One entry of a scenario's ``passes`` list, every bad field named (``passes[3].speed_kmh``);
    ``design``: the scenario's bridge file's bridge (None: the paper's)."""
    if not isinstance(p, Mapping):
        raise ConfigError(f"{where}: expected a mapping like {{speed_kmh: 30, road_class: A}}")
    unknown = sorted(set(p) - set(PASS_KEYS))
    if unknown:
        raise ConfigError(f"{where}.{unknown[0]}: unknown key")
    scour = parse_scour(p.get("scour"), where, design)
    try:
        return PassSpec(
            speed_kmh=number_field(p.get("speed_kmh", 30.0), f"{where}.speed_kmh"),
            road_class=str(p.get("road_class", "A")),
            seed=int_field(p.get("seed", default_seed), f"{where}.seed", minimum=0),
            scour=scour,
            mass_factor=number_field(p.get("mass_factor", 1.0), f"{where}.mass_factor"),
            day=number_field(p["day"], f"{where}.day") if "day" in p else None,
            direction=str(p.get("direction", "left_to_right")),
        )
    except ConfigError as exc:
        msg = str(exc)
        raise ConfigError(msg if msg.startswith(where) else f"{where}: {msg}") from None


def read_yaml(path: str | Path, what: str) -> Any:
    """A YAML document, or ConfigError naming the file and what is wrong with it."""
    try:
        return yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read {what}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from None
