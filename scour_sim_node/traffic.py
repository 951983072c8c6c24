"""A traffic scenario (``traffic:`` beside ``passes:``): a random stream of the fleet's vehicles.

Arrivals are a Poisson stream thinned by a minimum headway: each gap is ``min_headway_s`` plus an
exponential whose mean keeps the hour's rate (``vehicles_per_hour``, one number or 24 hourly values
from ``start_hour``), so the mean flow is the one asked for and no two vehicles are closer than the
headway. Each vehicle draws its type from ``mix``, its speed uniformly in ``speed_kmh`` and its mass
factor uniformly in its type's ``MASS_FACTORS`` range; one seeded stream gives every draw.

The 2-D deck carries every lane on one line: a faster vehicle may pass a slower one on it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bridge_model.config import ConfigError, ScourState, number_field
from scour_sim_node.config import ROAD_CLASSES, parse_scour
from scour_sim_node.fleet import FLEET, vehicle
from scour_sim_node.stream import ScourChange, StreamVehicle

MASS_FACTORS: dict[str, tuple[float, float]] = {
    "car": (0.9, 1.25),
    "truck2": (0.6, 1.3),
    "truck5": (0.15, 1.0),
}
"""Mass factor ranges per type: a car with one to five occupants; the paper's truck from part to
over its load; the articulated truck's trailer from empty to 40 t gross."""
TRAFFIC_KEYS = ("duration_s", "vehicles_per_hour", "start_hour", "mix", "speed_kmh", "road_class",
                "min_headway_s", "seed")  # fmt: skip


@dataclass(frozen=True)
class TrafficConfig:
    duration_s: float = 3600.0
    vehicles_per_hour: tuple[float, ...] = (120.0,)
    """One rate, or 24 hourly rates from midnight."""
    start_hour: float = 0.0
    """Hour of the day at t = 0 (where a 24-hour profile starts)."""
    mix: tuple[tuple[str, float], ...] = (("car", 0.8), ("truck2", 0.1), ("truck5", 0.1))
    speed_kmh: tuple[float, float] = (40.0, 90.0)
    road_class: str = "A"
    min_headway_s: float = 1.0
    seed: int = 0
    scour_schedule: tuple[ScourChange, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration_s) and 0 < self.duration_s <= 30 * 86_400):
            raise ConfigError(f"traffic.duration_s = {self.duration_s}: must be in (0, 30 days]")
        if len(self.vehicles_per_hour) not in (1, 24):
            raise ConfigError(
                f"traffic.vehicles_per_hour: {len(self.vehicles_per_hour)} values, expected 1 or 24 (hourly)"
            )
        for i, rate in enumerate(self.vehicles_per_hour):
            if not (math.isfinite(rate) and rate >= 0):
                raise ConfigError(f"traffic.vehicles_per_hour[{i}] = {rate}: must be ≥ 0")
            if rate * self.min_headway_s >= 3600.0:
                raise ConfigError(
                    f"traffic.vehicles_per_hour[{i}] = {rate:g}: more than one vehicle per"
                    f" min_headway_s = {self.min_headway_s:g} s"
                )
        if not 0 <= self.start_hour < 24:
            raise ConfigError(f"traffic.start_hour = {self.start_hour}: must be in [0, 24)")
        if not self.mix:
            raise ConfigError("traffic.mix: give at least one vehicle type, e.g. {car: 0.9, truck5: 0.1}")
        for kind, share in self.mix:
            if kind not in FLEET:
                raise ConfigError(f"traffic.mix.{kind}: unknown vehicle, choose from {', '.join(FLEET)}")
            if not (math.isfinite(share) and share >= 0):
                raise ConfigError(f"traffic.mix.{kind} = {share}: must be ≥ 0")
        total = sum(s for _, s in self.mix)
        if abs(total - 1.0) > 1e-6:
            raise ConfigError(f"traffic.mix: the fractions add up to {total:g}, not 1")
        lo, hi = self.speed_kmh
        if not (5.0 <= lo <= hi <= 200.0):
            raise ConfigError(f"traffic.speed_kmh = [{lo:g}, {hi:g}]: need 5 ≤ lo ≤ hi ≤ 200 km/h")
        if self.road_class != "smooth" and self.road_class not in ROAD_CLASSES:
            raise ConfigError(
                f"traffic.road_class = {self.road_class!r}: choose smooth or one of {', '.join(ROAD_CLASSES)}"
            )
        if not (math.isfinite(self.min_headway_s) and self.min_headway_s >= 0):
            raise ConfigError(f"traffic.min_headway_s = {self.min_headway_s}: must be ≥ 0")
        last = -math.inf
        for i, c in enumerate(self.scour_schedule):
            if not (0 <= c.at_s <= self.duration_s) or c.at_s < last:
                raise ConfigError(
                    f"scour_schedule[{i}].at_s = {c.at_s:g}: must be in [0, duration_s] and in order"
                )
            last = c.at_s

    def rate_per_s(self, t_s: float) -> float:
        """The arrival rate at ``t_s``, vehicles per second."""
        if len(self.vehicles_per_hour) == 1:
            return self.vehicles_per_hour[0] / 3600.0
        hour = int((self.start_hour + t_s / 3600.0) % 24)
        return self.vehicles_per_hour[hour] / 3600.0

    def scour_at(self, t_s: float) -> ScourState:
        """The scour asked for at ``t_s`` (before the first change: none)."""
        state = ScourState()
        for c in self.scour_schedule:
            if c.at_s <= t_s:
                state = c.scour
        return state

    @classmethod
    def from_dict(cls, traffic: Any, schedule: Any = None, where: str = "traffic") -> TrafficConfig:
        if not isinstance(traffic, Mapping):
            raise ConfigError(f"{where}: expected a mapping (duration_s, vehicles_per_hour, mix, …)")
        unknown = sorted(set(traffic) - set(TRAFFIC_KEYS))
        if unknown:
            raise ConfigError(f"{where}.{unknown[0]}: unknown key (known: {', '.join(TRAFFIC_KEYS)})")
        kw: dict[str, Any] = {}
        for key in ("duration_s", "start_hour", "min_headway_s"):
            if key in traffic:
                kw[key] = number_field(traffic[key], f"{where}.{key}")
        if "seed" in traffic:
            seed = traffic["seed"]
            if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
                raise ConfigError(f"{where}.seed = {seed!r}: must be an integer ≥ 0")
            kw["seed"] = seed
        if "vehicles_per_hour" in traffic:
            raw = traffic["vehicles_per_hour"]
            raw = raw if isinstance(raw, list) else [raw]
            kw["vehicles_per_hour"] = tuple(
                number_field(v, f"{where}.vehicles_per_hour[{i}]") for i, v in enumerate(raw)
            )
        if "mix" in traffic:
            mix = traffic["mix"]
            if not isinstance(mix, Mapping):
                raise ConfigError(f"{where}.mix: expected a mapping like {{car: 0.9, truck5: 0.1}}")
            kw["mix"] = tuple((str(k), number_field(v, f"{where}.mix.{k}")) for k, v in mix.items())
        if "speed_kmh" in traffic:
            sp = traffic["speed_kmh"]
            if not isinstance(sp, list) or len(sp) != 2:
                raise ConfigError(f"{where}.speed_kmh = {sp!r}: expected [lo, hi] in km/h")
            kw["speed_kmh"] = (number_field(sp[0], f"{where}.speed_kmh[0]"),
                               number_field(sp[1], f"{where}.speed_kmh[1]"))  # fmt: skip
        if "road_class" in traffic:
            kw["road_class"] = str(traffic["road_class"])
        kw["scour_schedule"] = _schedule(schedule or [])
        return cls(**kw)

    def to_dict(self) -> dict[str, Any]:
        return {
            "duration_s": self.duration_s,
            "vehicles_per_hour": list(self.vehicles_per_hour)
            if len(self.vehicles_per_hour) > 1
            else self.vehicles_per_hour[0],
            "start_hour": self.start_hour,
            "mix": dict(self.mix),
            "speed_kmh": list(self.speed_kmh),
            "road_class": self.road_class,
            "min_headway_s": self.min_headway_s,
            "seed": self.seed,
        }


def _schedule(raw: Any) -> tuple[ScourChange, ...]:
    if not isinstance(raw, list):
        raise ConfigError("scour_schedule: expected a list of {at_s, scour: {support: depth_m}}")
    out = []
    for i, item in enumerate(raw):
        where = f"scour_schedule[{i}]"
        if not isinstance(item, Mapping) or set(item) - {"at_s", "scour"} or "at_s" not in item:
            raise ConfigError(f"{where}: expected {{at_s: seconds, scour: {{support: depth_m}}}}")
        scour = parse_scour(item.get("scour"), where)  # the paper's bridge: a ScourState
        assert isinstance(scour, ScourState)
        out.append(ScourChange(number_field(item["at_s"], f"{where}.at_s"), scour))
    return tuple(out)


def arrivals(config: TrafficConfig, rng: np.random.Generator) -> list[float]:
    """Arrival times (front axle at the deck), s, in [0, duration_s)."""
    out: list[float] = []
    t = 0.0
    h = config.min_headway_s
    while True:
        rate = config.rate_per_s(t)
        if rate <= 0:
            # No traffic this hour: jump to the next hour boundary (of the profile's clock).
            hour_s = (config.start_hour * 3600.0 + t) % 3600.0
            t += 3600.0 - hour_s
            if t >= config.duration_s:
                return out
            continue
        gap = h + rng.exponential(1.0 / rate - h)
        t += gap
        if t >= config.duration_s:
            return out
        out.append(t)


def vehicles(config: TrafficConfig) -> list[StreamVehicle]:
    """The stream's vehicles, seeded: arrival, type, speed and mass of each."""
    rng = np.random.default_rng([config.seed, 15])
    times = arrivals(config, rng)
    kinds = [k for k, _ in config.mix]
    shares = np.array([s for _, s in config.mix])
    lo, hi = config.speed_kmh
    out = []
    for t in times:
        kind = kinds[int(rng.choice(len(kinds), p=shares))]
        speed = rng.uniform(lo, hi) / 3.6
        m_lo, m_hi = MASS_FACTORS[kind]
        out.append(StreamVehicle(vehicle(kind, float(rng.uniform(m_lo, m_hi))), float(speed), float(t)))
    return out
