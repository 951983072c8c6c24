"""What the simulator plays: a scenario's world — its passes, or a traffic stream — with the
integration settings, the truth factors and the site (the world's keys of a scenario file)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bridge_model.config import (
    DEFAULT_SENSORS,
    BridgeConfig,
    ConfigError,
    Factors,
    SensorSpec,
    int_field,
    number_field,
)
from scour_sim_node.config import PassSpec, SimulationConfig, parse_pass, read_yaml
from scour_sim_node.site import SiteRun
from scour_sim_node.traffic import TrafficConfig

WORLD_KEYS: tuple[str, ...] = (
    "seed", "dt", "free_vibration_s", "passes", "truth", "site", "traffic", "scour_schedule", "bridge",
)  # fmt: skip
"""Scenario keys the simulator reads; every other key belongs to the launcher's side."""


@dataclass(frozen=True)
class World:
    """What the simulator plays: the passes of a scenario and their integration settings."""

    passes: tuple[PassSpec, ...]
    seed: int = 42
    """Scenario seed; a pass without its own seed gets ``seed + index``."""
    dt: float = 0.001
    free_vibration_s: float = 32.0
    truth: Factors = field(default_factory=Factors)
    """The simulated bridge against the design model (SPEC §9); only the simulator applies it."""
    site: SiteRun | None = None
    """The weather the passes meet (None: the bridge as it is, passes back to back)."""
    traffic: TrafficConfig | None = None
    """A traffic stream instead of passes: then
    ``passes`` is empty and the sim plays one continuous stream."""
    design: BridgeConfig | None = None
    """The scenario's ``bridge:`` file's bridge (None: the paper's)."""
    bridge_file: str = ""
    """That file's path, resolved against the scenario's folder ("" for the paper's bridge)."""

    def bridge(self, design: BridgeConfig | None = None) -> BridgeConfig:
        """The bridge this world simulates: the design model (``design``, else the scenario's bridge
        file's, else the paper's) times the truth factors."""
        return (design or self.design or BridgeConfig()).with_factors(self.truth)

    @property
    def sensors(self) -> tuple[SensorSpec, ...]:
        """The sensors the world is measured at: the bridge file's, else the paper's S1–S4."""
        if self.design is not None and self.design.bridge is not None and self.design.bridge.sensors:
            return tuple(self.design.bridge.sensors)
        return DEFAULT_SENSORS

    @property
    def simulation(self) -> SimulationConfig:
        return SimulationConfig(dt=self.dt, free_vibration_s=self.free_vibration_s)

    @classmethod
    def from_scenario(cls, data: Any, base_dir: Path | None = None) -> World:
        """The world's keys of a scenario mapping (others are ignored here: the launcher checks them);
        ``base_dir``: where a ``site.file`` is looked for besides the working directory."""
        if not isinstance(data, Mapping):
            raise ConfigError("scenario: expected a mapping with a 'passes' list")
        seed = int_field(data.get("seed", 42), "seed", minimum=0)
        bridge_file, design = scenario_bridge(data.get("bridge"), base_dir)
        dt = number_field(data.get("dt", 0.001), "dt")
        free = number_field(data.get("free_vibration_s", 32.0), "free_vibration_s")
        truth = Factors.from_dict(data.get("truth") or {}, "truth")
        if data.get("traffic") is not None:
            for key in ("passes", "site"):
                if data.get(key) is not None:
                    raise ConfigError(f"{key}: a scenario gives either passes or traffic, not both")
            traffic = TrafficConfig.from_dict(data["traffic"], data.get("scour_schedule"))
            if design is not None:
                raise ConfigError("bridge: a traffic stream runs on the paper's bridge only (for now)")
            world = cls((), seed, dt, free, truth, None, traffic)
            world.simulation  # noqa: B018 — validates dt and free_vibration_s
            return world
        if data.get("scour_schedule") is not None:
            raise ConfigError("scour_schedule: only a traffic scenario has one (scour changes in its stream)")
        raw_passes = data.get("passes")
        if not isinstance(raw_passes, list) or not raw_passes:
            raise ConfigError("passes: must be a non-empty list of passes (or give traffic:)")
        passes = tuple(parse_pass(p, f"passes[{i}]", seed + i, design) for i, p in enumerate(raw_passes))
        site = SiteRun.from_dict(data["site"], base_dir, seed) if data.get("site") is not None else None
        if site is not None and design is not None:
            raise ConfigError("bridge: a site's weather runs on the paper's bridge only (for now)")
        _check_days(passes, site)
        world = cls(passes, seed, dt, free, truth, site, None, design, bridge_file)
        world.simulation  # noqa: B018 — validates dt and free_vibration_s
        if free < 4.0:
            raise ConfigError(f"free_vibration_s = {free}: the locator needs at least 4 s of free vibration")
        return world

    @classmethod
    def from_yaml(cls, path: str | Path) -> World:
        return cls.from_scenario(read_yaml(path, "scenario"), Path(path).parent)

    def passes_dicts(self) -> list[dict[str, Any]]:
        """The passes as a scenario file spells them (zero scour left out)."""
        return [
            {
                "speed_kmh": p.speed_kmh,
                "road_class": p.road_class,
                "seed": p.seed,
                "mass_factor": p.mass_factor,
                "scour": {k: v for k, v in p.scour.as_dict().items() if v},
                **({"day": p.day} if p.day is not None else {}),
                **({"direction": p.direction} if p.direction != "left_to_right" else {}),
            }
            for p in self.passes
        ]

    def site_dict(self) -> dict[str, Any] | None:
        """``site:`` as a scenario file spells it (the site's keys inline)."""
        if self.site is None:
            return None
        r = self.site
        return {
            **dataclasses.asdict(r.site),
            "start_day_of_year": r.start_day_of_year,
            "days": r.days,
            "seed": r.seed,
            "thermometers": dataclasses.asdict(r.thermometers),
        }


def scenario_bridge(raw: Any, base_dir: Path | None) -> tuple[str, BridgeConfig | None]:
    """A scenario's ``bridge: FILE`` (relative to the scenario's folder): its resolved path and its
    bridge; ("", None) when absent (the paper's bridge). ConfigError naming the file otherwise."""
    if raw is None:
        return "", None
    if not isinstance(raw, str) or not raw:
        raise ConfigError(f"bridge = {raw!r}: must be a bridge file's path (e.g. bridges/three_span.yaml)")
    from bridge_model.bridge_file import load_bridge

    path = Path(raw)
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    design = load_bridge(path)
    if design.bridge is None or not design.bridge.sensors:
        raise ConfigError(f"bridge: {path}: has no sensors (scourwatch design --write proposes them)")
    return str(path.resolve()), design


def _check_days(passes: tuple[PassSpec, ...], site: SiteRun | None) -> None:
    """With a site every pass says its day, in order, inside the site's days; without, none does."""
    for i, p in enumerate(passes):
        if site is None and p.day is not None:
            raise ConfigError(f"passes[{i}].day: a pass's day needs a site (site: {{file: …, days: …}})")
        if site is not None:
            if p.day is None:
                raise ConfigError(f"passes[{i}].day: missing (with a site every pass says when it comes)")
            if p.day >= site.days:
                raise ConfigError(
                    f"passes[{i}].day = {p.day:g}: the site runs {site.days} days (0 to {site.days})"
                )
            if i and p.day < (passes[i - 1].day or 0.0):
                raise ConfigError(
                    f"passes[{i}].day = {p.day:g}: before passes[{i - 1}]"
                    f" (day {passes[i - 1].day:g}); passes come in time order"
                )
