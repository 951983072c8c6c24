"""The site's weather and what it does to the bridge (SPEC §9: seasons move frequencies more than
small scour does). Only the simulator knows this; the locator sees thermometers.

Air temperature, °C, at time t (days from 1 January, 00:00):

    T(t) = mean − A·cos(2π (t − coldest) / 365) + w(day) + a·cos(2π (hour − warmest) / 24)

with w an AR(1) weather anomaly per day (marginal σ ``weather_sigma_c``, correlation time
``weather_correlation_days``), linearly interpolated between days so the series is continuous.
The deck's surface follows the air through a first-order lag (``deck_lag_hours``) and the concrete's
core the surface through another (``core_lag_hours``); the members' E follows the core:
E(T) = E·(1 + α (T − T_ref)). Frost: freezing degree-days (FDD, from daily means) drive a frost
front down from the surface by Stefan's formula h = β·√FDD; once the air warms, thawing
degree-days (TDD) drive a thaw front down from the surface the same way, h_t = β_t·√TDD;
frost below the thaw front stays frozen until the thaw front reaches it. A new cold day refreezes
the thawed top first (TDD paid back day for day). ``FrozenGround`` stiffens the springs in the
frozen band.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from bridge_model.config import (
    BridgeConfig,
    ConfigError,
    Factors,
    FrozenGround,
    build_dataclass,
    number_field,
)
from scour_sim_node.thermometer import ThermometerSpec, read

SHIPPED = ("mild", "continental")
"""The sites in the repository's ``sites/`` (``sites/NAME.yaml``): the campaign study's."""

REQUIRED = (
    "mean_c",
    "annual_amplitude_c",
    "coldest_day_of_year",
    "daily_amplitude_c",
    "weather_sigma_c",
    "weather_correlation_days",
)
"""What a site file must give; every other key has a documented default."""
DAYS_PER_YEAR = 365.0
SPIN_UP_DAYS = 120
"""Weather simulated before a run's start: the frost of a winter the run starts in, the lags, and
the thermometer record a locator has from before its first window (a site's weather station)."""
HOURS = 24


@dataclass(frozen=True)
class FrostConfig:
    stefan_beta_m: float = 0.04
    """β of Stefan's formula h = β·√FDD, m per √(°C·day). 0.02–0.05 for soils (Andersland &
    Ladanyi 2004, ch. 3: β = √(2 k_f / (L ρ_d w)) for k_f ≈ 1.5–2.5 W/m K, w 10–25 %): 1000 °C·days
    freeze ≈ 1.3 m at 0.04."""
    thaw_beta_m: float = 0.06
    """The same for the thaw front, from thawing degree-days since the frost began; larger than
    β because frozen ground thaws from below too (the ground's heat): the spring thaw takes
    ≈ 0.45 × the winter's FDD in TDD."""
    frozen_factor: float = 10.0
    """Stiffening of a frozen spring (``FrozenGround.factor``): frozen sand is 10–100× stiffer
    (Andersland & Ladanyi 2004, ch. 5; ASTM STP 1568, 2013); 10 is the low end."""
    supports: str = "lhs,rhs"
    """Supports whose soil freezes: the abutments; the pier's bed is under water."""


@dataclass(frozen=True)
class MaterialConfig:
    e_per_c: float = -0.002
    """Relative change of concrete E per °C (α). Concrete stiffens as it cools; model updating of
    short-span concrete bridges traces their seasonal frequency change to E(T) (Kim et al. 2022,
    Appl. Sci. 12:9757). −0.2 %/°C gives the deck modes ≈ −0.1 %/°C, between KW51's −0.06 %/°C
    (Maes & Lombaert 2021) and Z24's above-freezing slope (Peeters & De Roeck 2001)."""
    reference_c: float = 10.0
    """Temperature at which E is the bridge's own (the design or truth model), °C."""


@dataclass(frozen=True)
class SiteConfig:
    """One site's climate (the six keys of ``REQUIRED``) and how the bridge answers it."""

    mean_c: float = 10.0
    annual_amplitude_c: float = 8.0
    coldest_day_of_year: float = 20.0
    daily_amplitude_c: float = 4.0
    weather_sigma_c: float = 3.0
    weather_correlation_days: float = 3.0
    name: str = "site"
    warmest_hour: float = 15.0
    deck_lag_hours: float = 2.0
    """Deck surface behind the air (first-order lag)."""
    core_lag_hours: float = 8.0
    """Concrete core (what sets E) behind the deck surface the locator's thermometer reads."""
    frost: FrostConfig = field(default_factory=FrostConfig)
    material: MaterialConfig = field(default_factory=MaterialConfig)

    def __post_init__(self) -> None:
        for name in (*REQUIRED, "warmest_hour", "deck_lag_hours", "core_lag_hours"):
            number_field(getattr(self, name), name)
        for name in ("annual_amplitude_c", "daily_amplitude_c", "weather_sigma_c"):
            if getattr(self, name) < 0:
                raise ConfigError(f"{name} = {getattr(self, name):g}: must be ≥ 0")
        for name in ("weather_correlation_days", "deck_lag_hours", "core_lag_hours"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"{name} = {getattr(self, name):g}: must be > 0")
        if not 0 <= self.coldest_day_of_year < DAYS_PER_YEAR:
            raise ConfigError(f"coldest_day_of_year = {self.coldest_day_of_year:g}: must be in [0, 365)")
        if not -60 <= self.mean_c <= 40:
            raise ConfigError(f"mean_c = {self.mean_c:g}: must be in [-60, 40] °C")
        f = self.frost
        for name in ("stefan_beta_m", "thaw_beta_m"):
            if not 0 < number_field(getattr(f, name), f"frost.{name}") <= 1:
                raise ConfigError(f"frost.{name} = {getattr(f, name):g}: must be in (0, 1] m/√(°C·day)")
        FrozenGround(factor=f.frozen_factor, supports=f.supports)  # validates both
        if not -0.05 <= number_field(self.material.e_per_c, "material.e_per_c") <= 0.05:
            raise ConfigError(
                f"material.e_per_c = {self.material.e_per_c:g}: must be in [-0.05, 0.05] per °C"
            )

    @classmethod
    def from_dict(cls, data: Any, where: str = "site") -> SiteConfig:
        if not isinstance(data, Mapping):
            raise ConfigError(f"{where}: expected a mapping of site keys, got {type(data).__name__}")
        missing = [k for k in REQUIRED if k not in data]
        if missing:
            raise ConfigError(f"{where}: missing {', '.join(missing)} (a site needs {', '.join(REQUIRED)})")
        try:
            return build_dataclass(cls(), data, "")
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None

    @classmethod
    def from_yaml(cls, path: str | Path) -> SiteConfig:
        try:
            data = yaml.safe_load(Path(path).read_text())
        except (OSError, yaml.YAMLError) as exc:
            raise ConfigError(f"{path}: cannot read site file: {exc}") from exc
        site = cls.from_dict(data or {}, where=str(path))
        return site if site.name != "site" else dataclasses.replace(site, name=Path(path).stem)


def stefan_depth_m(degree_days: NDArray[np.float64] | float, beta_m: float) -> NDArray[np.float64]:
    """Stefan's formula h = β·√(degree-days), m."""
    return beta_m * np.sqrt(np.maximum(np.asarray(degree_days, dtype=float), 0.0))


def frost_layers(
    daily_mean_c: NDArray[np.float64], frost: FrostConfig
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(top, bottom) of the frozen layer at the end of each day, m below the surface.

    FDD accumulates over every day below 0 °C while frost remains; TDD over days above 0 °C
    since the frost began and is paid back by later freezing days (the thawed top refreezes).
    The frost is gone (both reset) once the thaw front reaches the frost front.
    """
    fdd = tdd = 0.0
    top = np.zeros(daily_mean_c.size)
    bottom = np.zeros(daily_mean_c.size)
    for d, t in enumerate(np.asarray(daily_mean_c, dtype=float)):
        if t < 0:
            if tdd > 0:
                tdd = max(0.0, tdd + t)
            else:
                fdd -= t
        elif fdd > 0:
            tdd += t
        h = float(stefan_depth_m(fdd, frost.stefan_beta_m))
        ht = float(stefan_depth_m(tdd, frost.thaw_beta_m))
        if fdd > 0 and ht >= h:
            fdd = tdd = 0.0
            h = ht = 0.0
        bottom[d], top[d] = h, min(ht, h)
    return top, bottom


def _lag(x: NDArray[np.float64], dt_h: float, tau_h: float) -> NDArray[np.float64]:
    """First-order lag dy/dt = (x − y)/τ, exact for x piecewise linear… to first order; y₀ = x₀."""
    a = math.exp(-dt_h / tau_h)
    y = np.empty_like(x)
    y[0] = x[0]
    for i in range(1, x.size):
        y[i] = a * y[i - 1] + (1.0 - a) * x[i]
    return y


@dataclass(frozen=True)
class Weather:
    """A seeded realisation of a site over whole days, hourly."""

    site: SiteConfig
    start_day: float
    """Day of year at t = 0 (0 = 1 January, 00:00)."""
    hours: NDArray[np.float64]
    """Hours since the start, one per hour of the run and of the ``SPIN_UP_DAYS`` + 1 before it."""
    air_c: NDArray[np.float64]
    deck_c: NDArray[np.float64]
    core_c: NDArray[np.float64]
    annual_c: NDArray[np.float64]
    """The annual cycle alone (hourly), for plots."""
    anomaly_c: NDArray[np.float64]
    """The weather anomaly alone (hourly)."""
    daily_c: NDArray[np.float64]
    """The daily cycle alone (hourly)."""
    daily_mean_c: NDArray[np.float64]
    """Mean air temperature of each day of the run."""
    frost_top_m: NDArray[np.float64]
    frost_bottom_m: NDArray[np.float64]
    """The frozen layer in force during each day of the run (as the previous day's mean left it)."""

    def at(self, t_days: float | NDArray[np.float64], series: str = "air_c") -> NDArray[np.float64]:
        """A series at times t (days since the start), linearly interpolated."""
        return np.interp(np.asarray(t_days, dtype=float) * HOURS, self.hours, getattr(self, series))

    def frozen(self, t_days: float) -> FrozenGround:
        """The frozen layer in force at time t (days since the start)."""
        d = min(max(math.floor(t_days), 0), self.frost_bottom_m.size - 1)
        if self.frost_bottom_m[d] <= self.frost_top_m[d]:
            return FrozenGround()
        f = self.site.frost
        return FrozenGround(
            round(float(self.frost_top_m[d]), 4),
            round(float(self.frost_bottom_m[d]), 4),
            f.frozen_factor,
            f.supports,
        )

    def e_factor(self, t_days: float) -> float:
        m = self.site.material
        return float(1.0 + m.e_per_c * (float(self.at(t_days, "core_c")) - m.reference_c))

    def bridge(self, t_days: float, bridge: BridgeConfig | None = None) -> BridgeConfig:
        """The bridge as the weather leaves it at time t: E of every member from the core
        temperature, the abutments' frozen layer."""
        b = bridge or BridgeConfig()
        e = self.e_factor(t_days)
        f = b.factors
        factors = dataclasses.replace(
            f, deck_E_factor=f.deck_E_factor * e, substructure_E_factor=f.substructure_E_factor * e
        )
        return dataclasses.replace(
            b, factors=Factors(**dataclasses.asdict(factors)), frozen=self.frozen(t_days)
        )


def simulate_weather(site: SiteConfig, days: int, seed: int, start_day: float = 0.0) -> Weather:
    """``days`` whole days of weather from day-of-year ``start_day``; seeded (the same site, days,
    start and seed give the same weather). Lags are spun up over the day before the start and the
    frost over the 120 days before it (a run that starts in winter finds the ground frozen)."""
    if days < 1:
        raise ConfigError(f"days = {days}: must be ≥ 1")
    spin = SPIN_UP_DAYS
    rng = np.random.default_rng([seed, 8608])
    n_days = days + spin + 1
    phi = math.exp(-1.0 / site.weather_correlation_days)
    w = np.empty(n_days + 1)
    w[0] = rng.normal(0.0, site.weather_sigma_c)
    shocks = rng.normal(0.0, site.weather_sigma_c * math.sqrt(1.0 - phi**2), n_days)
    for i in range(n_days):
        w[i + 1] = phi * w[i] + shocks[i]
    h = np.arange(-(spin + 1) * HOURS, days * HOURS + 1, dtype=float)
    day = start_day + h / HOURS
    annual = site.mean_c - site.annual_amplitude_c * np.cos(
        2 * math.pi * (day - site.coldest_day_of_year) / DAYS_PER_YEAR
    )
    anomaly = np.interp(h / HOURS, np.arange(-(spin + 1), days + 1) + 0.5, w[: n_days + 1])
    hour_of_day = np.mod(day * HOURS, HOURS)
    daily = site.daily_amplitude_c * np.cos(2 * math.pi * (hour_of_day - site.warmest_hour) / HOURS)
    air = annual + anomaly + daily
    deck = _lag(air, 1.0, site.deck_lag_hours)
    core = _lag(deck, 1.0, site.core_lag_hours)
    # daily means over whole days (24 hourly values) from the spin-up on
    whole = air[: (n_days) * HOURS].reshape(n_days, HOURS).mean(axis=1)
    top, bottom = frost_layers(whole, site.frost)
    keep = np.ones(h.size, bool)  # the spin-up too: the site's thermometer record before the start
    first = spin + 1
    return Weather(
        site,
        start_day,
        h[keep],
        air[keep],
        deck[keep],
        core[keep],
        annual[keep],
        anomaly[keep],
        daily[keep],
        whole[first : first + days],
        top[first - 1 : first - 1 + days],
        bottom[first - 1 : first - 1 + days],
    )


SITE_RUN_KEYS = ("file", "start_day_of_year", "days", "seed", "thermometers")
"""A scenario's ``site:`` keys besides the site's own (which may be given inline instead of ``file``)."""


@dataclass(frozen=True)
class SiteRun:
    """A scenario played on a site (``site:`` of a scenario file): the weather of ``days`` days from
    ``start_day_of_year``, the passes placed at their ``day`` (days since the start: sim time), the
    thermometers read every ``thermometers.interval_s`` from the start."""

    site: SiteConfig
    start_day_of_year: float = 120.0
    days: int = 14
    seed: int = 0
    thermometers: ThermometerSpec = field(default_factory=ThermometerSpec)

    def weather(self) -> Weather:
        return simulate_weather(self.site, self.days, self.seed, self.start_day_of_year)

    @classmethod
    def from_dict(cls, raw: Any, base_dir: Path | None, default_seed: int) -> SiteRun:
        """``site: {file: sites/mild.yaml, start_day_of_year: 150, days: 14}`` (``file`` relative to
        the scenario's folder), or the site's keys inline in place of ``file``."""
        if not isinstance(raw, Mapping):
            raise ConfigError("site: expected a mapping like {file: sites/mild.yaml, days: 14}")
        own = {k: v for k, v in raw.items() if k not in SITE_RUN_KEYS}
        if "file" in raw:
            if own:
                raise ConfigError(
                    f"site.{sorted(own)[0]}: give the site's keys in its file or inline, not both"
                )
            path = Path(str(raw["file"]))
            if not path.is_absolute() and base_dir is not None and not path.exists():
                path = base_dir / path
            site = SiteConfig.from_yaml(path)
        else:
            site = SiteConfig.from_dict(own, "site")
        start = number_field(raw.get("start_day_of_year", 120.0), "site.start_day_of_year")
        if not 0 <= start < DAYS_PER_YEAR:
            raise ConfigError(f"site.start_day_of_year = {start:g}: must be in [0, 365)")
        days = raw.get("days", 14)
        if isinstance(days, bool) or not isinstance(days, int) or not 1 <= days <= 3650:
            raise ConfigError(f"site.days = {days!r}: must be a whole number of days, 1–3650")
        seed = raw.get("seed", default_seed)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ConfigError(f"site.seed = {seed!r}: must be a non-negative integer")
        therm = raw.get("thermometers") or {}
        if not isinstance(therm, Mapping):
            raise ConfigError(
                "site.thermometers: expected a mapping like {sigma_c: 0.1, resolution_c: 0.0625}"
            )
        unknown = sorted(set(therm) - {f.name for f in dataclasses.fields(ThermometerSpec)})
        if unknown:
            raise ConfigError(
                f"site.thermometers.{unknown[0]}: unknown key (sigma_c, resolution_c, interval_s)"
            )
        return cls(site, start, days, seed, ThermometerSpec(**dict(therm)))


def site_readings(run: SiteRun) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
    """(times s since the start, {"air": °C, "deck": °C}): every reading the site's thermometers
    report, one per ``interval_s`` from t = 0 through its last day; seeded by the site's seed."""
    spec = run.thermometers
    t = np.arange(0.0, run.days * 86_400.0, spec.interval_s)
    air, deck = thermometer_readings(spec, run.weather(), t / 86_400.0, run.seed)
    return t, {"air": air, "deck": deck}


def thermometer_readings(
    spec: ThermometerSpec, weather: Weather, t_days: NDArray[np.float64], seed: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(air, deck) °C as the thermometers report them at ``t_days``: σ noise, then the
    resolution's rounding; one seeded stream (air's draws, then the deck's), the graph's and the
    campaign's alike."""
    rng = np.random.default_rng([seed, 16])
    return read(spec, weather.at(t_days, "air_c"), rng), read(spec, weather.at(t_days, "deck_c"), rng)
