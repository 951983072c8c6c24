"""Typed configuration of the bridge–soil model (SPEC §1), loadable from YAML.

Every quantity is in SI units (N, m, kg, s). Spring stiffnesses are *not* stored here: they are
computed from the soil parameters by :mod:`bridge_model.fem.soil` (paper Eq. 5–10). The sensors'
positions are part of the bridge (they are mesh nodes); the validation helpers here are shared by
every typed config of the project.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import yaml

from bridge_model.errors import UserError
from bridge_model.names import SUPPORTS


class ConfigError(UserError, ValueError):
    """A configuration value is missing, unknown, of the wrong type or out of range."""


def is_multiple(value: float, step: float) -> bool:
    n = value / step
    return abs(n - round(n)) < 1e-9 * max(1.0, abs(n))


def positive(obj: object, *names: str) -> None:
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
        positive(self, "EI", "rho_A")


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
        positive(self, "E", "rho")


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
        positive(self, "span_m", "column_height_m", "pile_length_m")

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
        positive(self, "k_subgrade", "gamma_eff", "K_lateral_earth", "z_mob_m", "shaft_perimeter_m")
        if not 0.0 < self.delta_deg < 90.0:
            raise ConfigError(f"delta_deg = {self.delta_deg}: must be between 0 and 90 degrees")


@dataclass(frozen=True)
class Mesh:
    element_m: float = 0.5
    """Frame element length everywhere, m; also the spring spacing Δz."""

    def __post_init__(self) -> None:
        positive(self, "element_m")


@dataclass(frozen=True)
class FrozenGround:
    """A frozen layer of the soil around some supports' piles (the seasons, SPEC §9).

    Frost enters from the ground surface (the pile head, original ground) down to ``bottom_m``;
    a spring thaw works down from the surface to ``top_m``, so the layer still frozen is
    [top_m, bottom_m]. Every spring's share of its tributary length (z − Δz, z] inside that layer
    is stiffened by ``factor``: frozen sand is one to two orders of magnitude stiffer than the
    same sand unfrozen (Andersland & Ladanyi, *Frozen Ground Engineering*, 2nd ed. 2004, ch. 5;
    ASTM STP 1568, *Mechanical Properties of Frozen Soils*, 2013). ``supports``: comma-separated
    supports whose soil freezes (the pier stands in the river, whose bed does not freeze).
    """

    top_m: float = 0.0
    bottom_m: float = 0.0
    factor: float = 1.0
    supports: str = "lhs,rhs"

    def __post_init__(self) -> None:
        for name in ("top_m", "bottom_m", "factor"):
            number_field(getattr(self, name), f"frozen.{name}")
        if not 0.0 <= self.top_m <= self.bottom_m:
            raise ConfigError(f"frozen layer {self.top_m:g}–{self.bottom_m:g} m: need 0 ≤ top_m ≤ bottom_m")
        if not 1.0 <= self.factor <= 1000.0:
            raise ConfigError(f"frozen.factor = {self.factor:g}: must be in [1, 1000]")
        unknown = set(self.support_list) - set(SUPPORTS)
        if unknown:
            raise ConfigError(f"frozen.supports = {self.supports!r}: {sorted(unknown)[0]!r} is not a support")

    @property
    def support_list(self) -> tuple[str, ...]:
        return tuple(s.strip() for s in self.supports.split(",") if s.strip())

    def stiffening(self, support: str, depth_m: Any, spacing_m: float) -> Any:
        """Factor on each spring of ``support`` at ``depth_m`` (tributary (z − Δz, z]): 1 outside
        the layer, ``factor`` inside, the frozen share's weighted mean across its edges."""
        z = np.asarray(depth_m, dtype=float)
        if support not in self.support_list or self.bottom_m <= self.top_m or self.factor == 1.0:
            return np.ones_like(z)
        inside = np.clip(np.minimum(z, self.bottom_m) - np.maximum(z - spacing_m, self.top_m), 0.0, None)
        return 1.0 + (self.factor - 1.0) * inside / spacing_m


SOIL_PROFILES: tuple[str, ...] = ("original", "rebased")
"""Post-scour soil conventions (SPEC §9): the remaining springs keep k·z from the original ground,
or are re-based to k·(z − d) from the scoured bed (the effective-stress argument of the API curves)."""

FACTOR_RANGE: tuple[float, float] = (0.5, 2.0)
"""Every factor of :class:`Factors` lies in this range."""


@dataclass(frozen=True)
class Factors:
    """How one bridge differs from the design model of Table 1 and §2.2.

    The world's truth (a scenario's ``truth:`` block, known only to the simulator) and the
    locator's updated model (fitted to its healthy baseline) are both a design model times these.
    The E factors scale EI and EA of their members' sections; ``mass_factor`` scales every
    member's mass per unit length; ``soil_stiffness_factor`` every lateral and vertical spring.
    """

    soil_stiffness_factor: float = 1.0
    deck_E_factor: float = 1.0
    substructure_E_factor: float = 1.0
    """Columns and piles."""
    mass_factor: float = 1.0
    soil_profile: str = "original"
    """'original' or 'rebased' (:data:`SOIL_PROFILES`); the same healthy bridge either way."""

    def __post_init__(self) -> None:
        lo, hi = FACTOR_RANGE
        for name in ("soil_stiffness_factor", "deck_E_factor", "substructure_E_factor", "mass_factor"):
            value = number_field(getattr(self, name), name)
            if not lo <= value <= hi:
                raise ConfigError(f"{name} = {value:g}: must be between {lo:g} and {hi:g}")
        if self.soil_profile not in SOIL_PROFILES:
            raise ConfigError(f"soil_profile = {self.soil_profile!r}: choose {' or '.join(SOIL_PROFILES)}")

    def E_factor(self, member: str) -> float:
        """The E factor of a member kind ('deck', 'column' or 'pile')."""
        return self.deck_E_factor if member == "deck" else self.substructure_E_factor

    def as_dict(self) -> dict[str, float | str]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Any, where: str = "truth") -> Factors:
        """A ``truth:`` block (or saved fit), every bad key or value named (``truth.mass_factor``)."""
        try:
            return build_dataclass(cls(), data if data is not None else {}, where)
        except ConfigError as exc:
            msg = str(exc)
            raise ConfigError(msg if msg.startswith(where) else f"{where}.{msg}") from None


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
    factors: Factors = field(default_factory=Factors)
    """This bridge against the design model (all 1, 'original': the design model itself)."""
    frozen: FrozenGround = field(default_factory=FrozenGround)
    """Frozen ground around the abutments (none by default: the seasons set it)."""
    bridge: Any = field(default=None, metadata={"yaml": False})
    """A bridge file's ``bridge_model.layout.BridgeLayout`` (``bridge_model.bridge_file``; not
    imported here, the layout is built on this module); None: the paper's bridge, laid out from
    ``sections`` and ``geometry`` (which a layout makes unused)."""

    def with_factors(self, factors: Factors) -> BridgeConfig:
        return dataclasses.replace(self, factors=factors)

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
            if not is_multiple(length, h):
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
        return build_dataclass(cls(), data, "")

    def to_dict(self) -> dict[str, Any]:
        """The YAML config's keys (a bridge file's layout is not one of them)."""
        out = dataclasses.asdict(dataclasses.replace(self, bridge=None))
        out.pop("bridge")
        return out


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
        return cls(**parse_depths(items, SUPPORTS))

    def validate_for(self, config: BridgeConfig) -> None:
        """Raise ConfigError unless every depth leaves more than the lowest spring pair's spacing
        of pile buried (0 ≤ d < pile length − Δz): any real depth, not only whole pairs."""
        depths = self.as_dict()
        if config.bridge is not None:  # another bridge's supports: only the depths given count
            depths = {k: v for k, v in depths.items() if v}
        check_depths(config, depths)


Depths = ScourState | Mapping[str, float]
"""Scour per support: the paper's ``ScourState``, or support name → depth (m) on any bridge."""


class SupportDepths(Mapping[str, float]):
    """Support name → scour depth (m) on any bridge, frozen and hashable: a cache key for one
    scour state's dynamics, as ``ScourState`` is for the paper's bridge. Supports not named
    have none."""

    __slots__ = ("_items",)

    def __init__(self, depths: Mapping[str, float] | None = None) -> None:
        self._items = tuple(sorted((str(k), float(v)) for k, v in (depths or {}).items() if float(v) != 0.0))

    def __getitem__(self, key: str) -> float:
        for k, v in self._items:
            if k == key:
                return v
        raise KeyError(key)

    def __iter__(self) -> Iterator[str]:
        return (k for k, _ in self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __hash__(self) -> int:
        return hash(self._items)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, SupportDepths) and other._items == self._items

    def __repr__(self) -> str:
        return f"SupportDepths({dict(self._items)})"

    def validate_for(self, config: BridgeConfig) -> None:
        """As ``ScourState.validate_for``: every depth names a support and leaves pile buried."""
        check_depths(config, dict(self._items))

    def as_dict(self) -> dict[str, float]:
        return dict(self._items)


def parse_depths(items: list[str] | None, supports: tuple[str, ...]) -> dict[str, float]:
    """Support → depth from CLI items such as ``["p1=2", "west=1.5"]`` (``all=5``: every support)."""
    depths: dict[str, float] = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        name = name.strip().lower()
        if not sep:
            raise ConfigError(f"--scour {item!r}: expected SUPPORT=DEPTH, e.g. {supports[-1]}=2")
        if name not in (*supports, "all"):
            raise ConfigError(
                f"--scour {item!r}: unknown support {name!r} (choose {', '.join(supports)} or all)"
            )
        try:
            depth = float(text)
        except ValueError:
            raise ConfigError(f"--scour {item!r}: depth {text!r} is not a number") from None
        for s in supports if name == "all" else (name,):
            depths[s] = depth
    return depths


def depths_dict(scour: Depths) -> dict[str, float]:
    """A scour state as support → depth (m), whichever form it came in."""
    return scour.as_dict() if isinstance(scour, ScourState) else {k: float(v) for k, v in scour.items()}


def depth_of(scour: Depths, support: str) -> float:
    """The scour depth of ``support`` (0 where none is given)."""
    if isinstance(scour, ScourState):
        return float(getattr(scour, support, 0.0))
    return float(scour.get(support, 0.0))


def pile_lengths(config: BridgeConfig) -> dict[str, float]:
    """Each support's embedded pile length, m."""
    if config.bridge is None:
        return dict.fromkeys(SUPPORTS, config.geometry.pile_length_m)
    return {s.name: s.pile_length_m for s in config.bridge.supports}


def check_depths(config: BridgeConfig, depths: Mapping[str, float]) -> None:
    """Raise ConfigError unless every depth names a support and leaves more than the lowest
    spring pair's spacing of its pile buried (0 ≤ d < pile length − Δz)."""
    piles = pile_lengths(config)
    for name, depth in depths.items():
        if name not in piles:
            raise ConfigError(
                f"scour {name}: not a support of this bridge (its supports: {', '.join(piles)})"
            )
        d = number_field(depth, f"scour {name}")
        if d < 0:
            raise ConfigError(f"scour {name} = {d:g} m: depth cannot be negative")
        limit = piles[name] - config.mesh.element_m
        if d >= limit - 1e-9:
            raise ConfigError(
                f"scour {name} = {d:g} m: must be less than {limit:g} m "
                f"(the {piles[name]:g} m pile less one spring spacing must stay buried)"
            )


def buried_fraction(config: BridgeConfig, scour_m: float, depth_m: Any) -> Any:
    """Share of each spring's tributary length (z − Δz, z] still below a bed scoured ``scour_m``
    deep. A spring pair entirely above the bed (z ≤ d) is removed; the pair at the scour front
    keeps its buried fraction (z − d)/Δz of its stiffness; pairs below keep all of it. At whole
    spring spacings this is the paper's rule (the top d/Δz pairs removed)."""
    dz = config.mesh.element_m
    return np.clip((np.asarray(depth_m, dtype=float) - scour_m) / dz, 0.0, 1.0)


T = TypeVar("T")


def yaml_number(value: Any, path: str) -> float:
    """A config number; also one YAML 1.1 reads as a string (PyYAML takes ``2.0e7`` for text: its
    floats need the exponent's sign, ``2.0e+7``)."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            pass
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{path} = {value!r}: must be a number")
    return float(value)


def build_dataclass(default: T, data: Any, where: str) -> T:
    """Override a (nested) frozen dataclass from a mapping, naming any unknown or bad field."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where or 'config'}: expected a mapping, got {type(data).__name__}")
    known = [f.name for f in fields(default) if f.metadata.get("yaml", True)]  # type: ignore[arg-type]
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
            overrides[name] = build_dataclass(current, value, path)
        elif isinstance(current, str):
            if not isinstance(value, str):
                raise ConfigError(f"{path} = {value!r}: must be a string")
            overrides[name] = value
        else:
            overrides[name] = yaml_number(value, path)
    try:
        return dataclasses.replace(default, **overrides)  # type: ignore[type-var]
    except ConfigError as exc:
        raise ConfigError(f"{where}.{exc}" if where else str(exc)) from None


@dataclass(frozen=True)
class SensorSpec:
    """A horizontal (longitudinal) accelerometer on a support column (or at deck level on it)."""

    name: str
    support: str
    height_m: float
    """Height above the pile head (ground), m; the column height puts it at deck level."""

    def __post_init__(self) -> None:
        # Which supports exist is the bridge's to say (``bridge_file`` checks a file's sensors).
        if not isinstance(self.support, str) or not self.support:
            raise ConfigError(f"sensor {self.name}: support {self.support!r} must be a support's name")


DEFAULT_SENSORS: tuple[SensorSpec, ...] = (
    SensorSpec("S1", "lhs", 0.5),
    SensorSpec("S2", "pier", 6.0),
    SensorSpec("S3", "rhs", 0.5),
    SensorSpec("S4", "pier", 0.0),
)
"""SPEC §2: the anti-nodes of M4 (S1), M1 (S2), M5 (S3) and M6 (S4)."""


def number_field(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{name} = {value!r}: must be a number")
    if not math.isfinite(value):
        raise ConfigError(f"{name} = {value}: must be finite")
    return float(value)


def int_field(value: Any, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f"{name} = {value!r}: must be an integer ≥ {minimum}")
    return value
