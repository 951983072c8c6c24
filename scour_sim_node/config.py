"""Typed configuration of the bridge–soil model (SPEC §1), loadable from YAML.

Every quantity is in SI units (N, m, kg, s). Spring stiffnesses are *not* stored here: they are
computed from the soil parameters by :mod:`scour_sim_node.fem.soil` (paper Eq. 5–10).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, TypeVar

import yaml

SUPPORTS: tuple[str, ...] = ("lhs", "pier", "rhs")
"""Support names, left to right: LHS abutment, central pier, RHS abutment."""

SUPPORT_TITLES: dict[str, str] = {"lhs": "LHS abutment", "pier": "pier", "rhs": "RHS abutment"}


class ConfigError(ValueError):
    """A configuration value is missing, unknown, of the wrong type or out of range."""


def _is_multiple(value: float, step: float) -> bool:
    n = value / step
    return abs(n - round(n)) < 1e-9 * max(1.0, abs(n))


def _positive(obj: object, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{name} = {value!r}: must be a number")
        if not (math.isfinite(value) and value > 0):
            raise ConfigError(f"{name} = {value}: must be positive")


@dataclass(frozen=True)
class Section:
    """Grouped section properties of one member group (paper Table 1)."""

    EI: float
    """Flexural rigidity, N·m²."""
    rho_A: float
    """Mass per unit length, kg/m."""

    def __post_init__(self) -> None:
        _positive(self, "EI", "rho_A")


@dataclass(frozen=True)
class Sections:
    """Table 1 of the paper, converted to SI (kN·m² × 1e3)."""

    deck: Section = Section(EI=1.032e11, rho_A=2.284e4)
    lhs_abutment: Section = Section(EI=8.694e8, rho_A=4.241e3)
    pier: Section = Section(EI=3.980655e10, rho_A=17325.0)
    rhs_abutment: Section = Section(EI=1.0626e9, rho_A=4.241e3)
    abutment_pile: Section = Section(EI=2.2266e9, rho_A=6.7858e3)
    pier_pile: Section = Section(EI=4.3488e9, rho_A=8.4823e3)

    def column(self, support: str) -> Section:
        return {"lhs": self.lhs_abutment, "pier": self.pier, "rhs": self.rhs_abutment}[support]

    def pile(self, support: str) -> Section:
        return self.pier_pile if support == "pier" else self.abutment_pile


@dataclass(frozen=True)
class Material:
    """One material for every member; axial rigidity EA = E·(ρA/ρ)."""

    E: float = 35e9
    """Young's modulus, Pa."""
    rho: float = 2400.0
    """Density, kg/m³."""

    def __post_init__(self) -> None:
        _positive(self, "E", "rho")


@dataclass(frozen=True)
class Geometry:
    """Reconstructed geometry (SPEC §1): two spans, three integral supports on pile lines."""

    span_m: float = 25.0
    """Length of each of the two spans, m."""
    column_height_m: float = 6.0
    """Deck level above the pile heads (ground), m."""
    pile_length_m: float = 15.0
    """Embedded pile length below the pile head, m."""

    def __post_init__(self) -> None:
        _positive(self, "span_m", "column_height_m", "pile_length_m")

    @property
    def support_x(self) -> dict[str, float]:
        """Horizontal position of each support, m from the LHS abutment."""
        return {"lhs": 0.0, "pier": self.span_m, "rhs": 2.0 * self.span_m}

    @property
    def deck_length_m(self) -> float:
        return 2.0 * self.span_m


@dataclass(frozen=True)
class Soil:
    """Medium dense sand, API small-strain stiffness (paper §2.2)."""

    k_subgrade: float = 16_667e3
    """Coefficient of lateral subgrade reaction k, N/m³ (Eq. 5–6)."""
    gamma_eff: float = 9e3
    """Effective unit weight γ′, N/m³."""
    delta_deg: float = 25.0
    """Pile–soil friction angle δ, degrees (Eq. 9)."""
    K_lateral_earth: float = 1.0
    """Coefficient of lateral earth pressure K (Eq. 9), 1 for full-displacement piles."""
    z_mob_m: float = 0.00254
    """Displacement that mobilises t_max (Eq. 8), m."""
    shaft_perimeter_m: float = 6.0 * math.pi
    """Combined pile-group perimeter over which each vertical spring acts, m."""

    def __post_init__(self) -> None:
        _positive(self, "k_subgrade", "gamma_eff", "K_lateral_earth", "z_mob_m", "shaft_perimeter_m")
        if not 0.0 < self.delta_deg < 90.0:
            raise ConfigError(f"delta_deg = {self.delta_deg}: must be between 0 and 90 degrees")


@dataclass(frozen=True)
class Mesh:
    element_m: float = 0.5
    """Frame element length everywhere, m; also the spring spacing Δz."""

    def __post_init__(self) -> None:
        _positive(self, "element_m")


@dataclass(frozen=True)
class BridgeConfig:
    """Everything the bridge–soil FE model needs. Defaults reproduce the paper's Table 4."""

    material: Material = field(default_factory=Material)
    sections: Sections = field(default_factory=Sections)
    geometry: Geometry = field(default_factory=Geometry)
    soil: Soil = field(default_factory=Soil)
    mesh: Mesh = field(default_factory=Mesh)
    damping_ratio: float = 0.02
    """Rayleigh damping ratio ζ imposed on modes 1 and 2 (Eq. 3)."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.damping_ratio < 1.0:
            raise ConfigError(f"damping_ratio = {self.damping_ratio}: must be in [0, 1)")
        h = self.mesh.element_m
        g = self.geometry
        for name, length in (
            ("geometry.span_m", g.span_m),
            ("geometry.column_height_m", g.column_height_m),
            ("geometry.pile_length_m", g.pile_length_m),
        ):
            if not _is_multiple(length, h):
                raise ConfigError(
                    f"{name} = {length}: must be a whole number of mesh.element_m = {h} m elements"
                )

    @classmethod
    def from_yaml(cls, path: str | Path) -> BridgeConfig:
        try:
            data = yaml.safe_load(Path(path).read_text())
        except (OSError, yaml.YAMLError) as exc:
            raise ConfigError(f"{path}: cannot read bridge config: {exc}") from exc
        return cls.from_dict(data or {})

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> BridgeConfig:
        return _build(cls(), data, "")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class ScourState:
    """Scour depth per support, m below the pile head (original ground)."""

    lhs: float = 0.0
    pier: float = 0.0
    rhs: float = 0.0

    def __post_init__(self) -> None:
        for name in SUPPORTS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ConfigError(f"scour {name} = {value!r}: must be a number of metres")
            if not math.isfinite(value):
                raise ConfigError(f"scour {name} = {value}: must be finite")
            if value < 0:
                raise ConfigError(f"scour {name} = {value} m: depth cannot be negative")

    def as_dict(self) -> dict[str, float]:
        return {s: float(getattr(self, s)) for s in SUPPORTS}

    @classmethod
    def parse(cls, items: list[str] | None) -> ScourState:
        """Parse CLI items such as ``["pier=2", "lhs=1.5"]`` (``all=5`` sets every support)."""
        depths: dict[str, float] = {}
        for item in items or []:
            name, sep, text = item.partition("=")
            name = name.strip().lower()
            if not sep:
                raise ConfigError(f"--scour {item!r}: expected SUPPORT=DEPTH, e.g. pier=2")
            if name not in (*SUPPORTS, "all"):
                raise ConfigError(
                    f"--scour {item!r}: unknown support {name!r} (choose lhs, pier, rhs or all)"
                )
            try:
                depth = float(text)
            except ValueError:
                raise ConfigError(f"--scour {item!r}: depth {text!r} is not a number") from None
            for s in SUPPORTS if name == "all" else (name,):
                depths[s] = depth
        return cls(**depths)

    def validate_for(self, config: BridgeConfig) -> None:
        """Raise ConfigError unless every depth removes a whole number of spring pairs."""
        dz = config.mesh.element_m
        pile = config.geometry.pile_length_m
        for name in SUPPORTS:
            depth = getattr(self, name)
            if not _is_multiple(depth, dz):
                raise ConfigError(
                    f"scour {name} = {depth} m: must be a whole number of spring spacings "
                    f"({dz} m), e.g. {math.floor(depth / dz) * dz:g} or {math.ceil(depth / dz) * dz:g}"
                )
            if depth >= pile - 1e-9:
                raise ConfigError(
                    f"scour {name} = {depth} m: at or below the {pile:g} m pile toe; "
                    f"at least one spring pair must remain (max {pile - dz:g} m)"
                )

    def pairs_removed(self, config: BridgeConfig) -> dict[str, int]:
        self.validate_for(config)
        dz = config.mesh.element_m
        return {s: round(getattr(self, s) / dz) for s in SUPPORTS}


T = TypeVar("T")


def _build(default: T, data: Any, where: str) -> T:
    """Override a (nested) frozen dataclass from a mapping, naming any unknown or bad field."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where or 'config'}: expected a mapping, got {type(data).__name__}")
    known = [f.name for f in fields(default)]  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError(
            f"{where + '.' if where else ''}{unknown[0]}: unknown key (known: {', '.join(known)})"
        )
    overrides: dict[str, Any] = {}
    for name, value in data.items():
        current = getattr(default, name)
        path = f"{where}.{name}" if where else name
        if dataclasses.is_dataclass(current):
            overrides[name] = _build(current, value, path)
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path} = {value!r}: must be a number")
        else:
            overrides[name] = float(value)
    try:
        return dataclasses.replace(default, **overrides)  # type: ignore[type-var]
    except ConfigError as exc:
        raise ConfigError(f"{where}.{exc}" if where else str(exc)) from None


# --------------------------------------------------------------------------------------------
# Vehicle, road, sensors and time integration (SPEC §2–3)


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
        _positive(self, *(f.name for f in fields(self)))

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
        _positive(
            self, "gd_n0_class_a", "n0_cycles_per_m", "waviness", "sample_spacing_m", "n_min_cycles_per_m"
        )

    def gd_n0(self, road_class: str) -> float:
        """Gd(n0) of an ISO class, m³; 'smooth' is a perfectly flat road."""
        if road_class == "smooth":
            return 0.0
        if road_class not in ROAD_CLASSES:
            raise ConfigError(f"road class {road_class!r}: choose one of {', '.join(ROAD_CLASSES)} or smooth")
        return self.gd_n0_class_a * 4.0 ** ROAD_CLASSES.index(road_class)


@dataclass(frozen=True)
class SensorSpec:
    """A horizontal (longitudinal) accelerometer on a support column (or at deck level on it)."""

    name: str
    support: str
    height_m: float
    """Height above the pile head (ground), m; the column height puts it at deck level."""

    def __post_init__(self) -> None:
        if self.support not in SUPPORTS:
            raise ConfigError(f"sensor {self.name}: support {self.support!r} is not one of {SUPPORTS}")


DEFAULT_SENSORS: tuple[SensorSpec, ...] = (
    SensorSpec("S1", "lhs", 0.5),
    SensorSpec("S2", "pier", 6.0),
    SensorSpec("S3", "rhs", 0.5),
    SensorSpec("S4", "pier", 0.0),
)
"""SPEC §2: the anti-nodes of M4 (S1), M1 (S2), M5 (S3) and M6 (S4)."""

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


@dataclass(frozen=True)
class PassSpec:
    """One vehicle crossing: its speed, road, seed and the scour state in force."""

    speed_kmh: float = 30.0
    road_class: str = "A"
    seed: int = 0
    scour: ScourState = field(default_factory=ScourState)
    mass_factor: float = 1.0
    """Every truck mass and inertia times this (truck loading)."""

    def __post_init__(self) -> None:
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

    @property
    def speed_m_per_s(self) -> float:
        return self.speed_kmh / 3.6


# --------------------------------------------------------------------------------------------
# Scenario: a sequence of passes through the node graph


SENSOR_NAMES: tuple[str, ...] = tuple(s.name for s in DEFAULT_SENSORS)


def _faults_field(raw: Any, n_passes: int) -> dict[str, tuple[dict[str, Any], ...]]:
    """``faults: [{sensor: S2, kind: gap, pass: 3, at_s: 10, duration_s: 1}, …]`` checked field by field."""
    from sensor_nodes.faults import Fault

    if not isinstance(raw, list):
        raise ConfigError("faults: must be a list like [{sensor: S2, kind: gap, pass: 3}]")
    out: dict[str, list[dict[str, Any]]] = {}
    for i, f in enumerate(raw):
        where = f"faults[{i}]"
        if not isinstance(f, Mapping):
            raise ConfigError(f"{where}: expected a mapping like {{sensor: S2, kind: gap, pass: 3}}")
        unknown = sorted(set(f) - {"sensor", "kind", "pass", "at_s", "duration_s", "value"})
        if unknown:
            raise ConfigError(f"{where}.{unknown[0]}: unknown key")
        sensor = f.get("sensor")
        if sensor not in SENSOR_NAMES:
            raise ConfigError(f"{where}.sensor = {sensor!r}: must be one of {', '.join(SENSOR_NAMES)}")
        pass_id = _int_field(f.get("pass", 0), f"{where}.pass", minimum=0)
        if pass_id >= n_passes:
            raise ConfigError(f"{where}.pass = {pass_id}: the scenario has passes 0–{n_passes - 1}")
        item: dict[str, Any] = {"kind": f.get("kind"), "pass_id": pass_id}
        item.update({k: f[k] for k in ("at_s", "duration_s", "value") if k in f})
        try:
            Fault(**item)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{where}: {exc}") from None
        out.setdefault(str(sensor), []).append(item)
    return {s: tuple(v) for s, v in out.items()}


@dataclass(frozen=True)
class Scenario:
    """What ``scourwatch run`` plays through the graph (YAML; every field named in its errors)."""

    passes: tuple[PassSpec, ...]
    seed: int = 42
    dt: float = 0.001
    free_vibration_s: float = 32.0
    snr: dict[str, float] = field(default_factory=lambda: {s: 10.0 for s in SENSOR_NAMES})
    """Power SNR per sensor (sensor_nodes.noise states the definition)."""
    baseline_passes: int = 3
    faults: dict[str, tuple[dict[str, Any], ...]] = field(default_factory=dict)
    """Injected sensor faults (tests, soaks): sensor → its faults (sensor_nodes.faults.Fault fields)."""

    def faults_json(self, sensor: str) -> str:
        """The sensor node's ``faults`` parameter."""
        import json

        return json.dumps(list(self.faults.get(sensor, ())))

    @property
    def simulation(self) -> SimulationConfig:
        return SimulationConfig(dt=self.dt, free_vibration_s=self.free_vibration_s)

    @classmethod
    def from_yaml(cls, path: str | Path) -> Scenario:
        try:
            data = yaml.safe_load(Path(path).read_text())
        except OSError as exc:
            raise ConfigError(f"{path}: cannot read scenario: {exc.strerror}") from None
        except yaml.YAMLError as exc:
            raise ConfigError(f"{path}: not valid YAML: {exc}") from None
        return cls.from_dict(data)

    @classmethod
    def from_dict(cls, data: Any) -> Scenario:
        if not isinstance(data, Mapping):
            raise ConfigError("scenario: expected a mapping with a 'passes' list")
        known = {"seed", "dt", "free_vibration_s", "snr", "baseline_passes", "passes", "faults"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"{unknown[0]}: unknown scenario key (known: {', '.join(sorted(known))})")
        seed = _int_field(data.get("seed", 42), "seed", minimum=0)
        baseline = _int_field(data.get("baseline_passes", 3), "baseline_passes", minimum=2)
        dt = _number_field(data.get("dt", 0.001), "dt")
        free = _number_field(data.get("free_vibration_s", 32.0), "free_vibration_s")
        snr_raw = data.get("snr", 10.0)
        if isinstance(snr_raw, Mapping):
            bad = sorted(set(snr_raw) - set(SENSOR_NAMES))
            if bad:
                raise ConfigError(f"snr.{bad[0]}: unknown sensor (known: {', '.join(SENSOR_NAMES)})")
            snr = {s: _number_field(snr_raw.get(s, 10.0), f"snr.{s}") for s in SENSOR_NAMES}
        else:
            value = _number_field(snr_raw, "snr")
            snr = {s: value for s in SENSOR_NAMES}
        for s, v in snr.items():
            if not 0.1 <= v <= 1e6:
                raise ConfigError(f"snr.{s} = {v}: must be between 0.1 and 1e6 (a power ratio)")
        raw_passes = data.get("passes")
        if not isinstance(raw_passes, list) or not raw_passes:
            raise ConfigError("passes: must be a non-empty list of passes")
        passes = []
        for i, p in enumerate(raw_passes):
            where = f"passes[{i}]"
            if not isinstance(p, Mapping):
                raise ConfigError(f"{where}: expected a mapping like {{speed_kmh: 30, road_class: A}}")
            unknown = sorted(set(p) - {"speed_kmh", "road_class", "scour", "seed", "mass_factor"})
            if unknown:
                raise ConfigError(f"{where}.{unknown[0]}: unknown key")
            scour_raw = p.get("scour", {}) or {}
            if not isinstance(scour_raw, Mapping):
                raise ConfigError(f"{where}.scour: expected a mapping like {{pier: 5.0}}")
            bad = sorted(set(scour_raw) - set(SUPPORTS))
            if bad:
                raise ConfigError(f"{where}.scour.{bad[0]}: unknown support (lhs, pier or rhs)")
            try:
                scour = ScourState(
                    **{k: _number_field(v, f"{where}.scour.{k}") for k, v in scour_raw.items()}
                )
                scour.validate_for(BridgeConfig())
                spec = PassSpec(
                    speed_kmh=_number_field(p.get("speed_kmh", 30.0), f"{where}.speed_kmh"),
                    road_class=str(p.get("road_class", "A")),
                    seed=_int_field(p.get("seed", seed + i), f"{where}.seed", minimum=0),
                    scour=scour,
                    mass_factor=_number_field(p.get("mass_factor", 1.0), f"{where}.mass_factor"),
                )
            except ConfigError as exc:
                msg = str(exc)
                raise ConfigError(msg if msg.startswith(where) else f"{where}: {msg}") from None
            passes.append(spec)
        faults = _faults_field(data.get("faults") or [], len(passes))
        try:
            scenario = cls(tuple(passes), seed, dt, free, snr, baseline, faults)
            scenario.simulation  # noqa: B018 — validates dt and free_vibration_s
        except ConfigError:
            raise
        if free < 4.0:
            raise ConfigError(f"free_vibration_s = {free}: the locator needs at least 4 s of free vibration")
        return scenario

    def to_dict(self) -> dict[str, Any]:
        return {
            "seed": self.seed,
            "dt": self.dt,
            "free_vibration_s": self.free_vibration_s,
            "snr": dict(self.snr),
            "baseline_passes": self.baseline_passes,
            "passes": [
                {
                    "speed_kmh": p.speed_kmh,
                    "road_class": p.road_class,
                    "seed": p.seed,
                    "mass_factor": p.mass_factor,
                    "scour": {k: v for k, v in p.scour.as_dict().items() if v},
                }
                for p in self.passes
            ],
            "faults": [
                {"sensor": sensor, **{("pass" if k == "pass_id" else k): v for k, v in f.items()}}
                for sensor, items in self.faults.items()
                for f in items
            ],
        }


def _number_field(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{name} = {value!r}: must be a number")
    if not math.isfinite(value):
        raise ConfigError(f"{name} = {value}: must be finite")
    return float(value)


def _int_field(value: Any, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f"{name} = {value!r}: must be an integer ≥ {minimum}")
    return value
