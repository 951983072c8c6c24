"""A campaign: days of weather on one site, windows of free vibration through the locator's cores
in time order, scour events that ramp in, and how a compensated locator fares (issue 14).

The world (only here): the site's weather (``scour_sim_node.site``) sets each window's bridge —
E of every member from the concrete's core temperature, the abutments' frozen layer — and the
scour event its depth at that moment. Each window's free vibration rings from the state a real
VBI pass left the bridge in (a library of ``library_passes`` passes: random speeds, roads and
masses), in closed form in that window's modes (``scour_sim_node.modal``): no time stepping. The
accelerometers (µg/√Hz) and the thermometers (σ, resolution) add their noise; the window starts
at the true departure (the axle detector's ±2 ms, which the sensors' study measured, would not
change a frequency).

The locator (never told the world): the training period's healthy windows fit the compensation
(``locator_node.compensate``), the rest are decided in time order — once per compensation model,
on the very same identified windows, so the models compare on equal terms. Identification runs
in worker processes (a day per task); decisions in this process."""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bridge_model.config import BridgeConfig, ConfigError, FrozenGround, ScourState
from bridge_model.fem.bridge import assemble
from bridge_model.fem.modes import labelled_frequencies
from bridge_model.names import SUPPORTS
from locator_node.baseline import Baseline
from locator_node.compensate import (
    MODELS,
    SITE_COMPENSATION,
    SITE_FALSE_ALARM_RATE,
    SITE_PERSIST,
    Compensation,
    Conditions,
    Thermometers,
)
from locator_node.identify import ModalEstimate
from locator_node.locate import PLAN, Locator, LocatorConfig
from scour_sim_node.config import PassSpec
from scour_sim_node.modal import E_RATIO_RESOLVE, ModalBasis, free_decay, modal_basis
from scour_sim_node.site import SPIN_UP_DAYS, SiteConfig, Weather, simulate_weather
from scour_sim_node.site import thermometer_readings as read_thermometers
from scour_sim_node.thermometer import ThermometerSpec
from scour_sim_node.vbi import Pass
from scourwatch.studies import parallel
from sensor_nodes.physics import SensorNoise, SensorSpec

FS = 1000.0


WINDOW_S = 16.5
"""Free vibration per window: M1's 16 s fit and the decimation filter's start-up."""


TEST_PLAN_KEYS = ("S2/M1", "S4/M1", "S1/M4", "S3/M5", "S4/M6")
"""After training only the decision modes are identified (M1 at the deck and the pier foot); the
deck modes M2/M3 that the abutment bands exclude sit where the compensation predicts them."""


@dataclass(frozen=True)
class ScourEvent:
    """Scour at one support that starts on a campaign day and deepens linearly to its depth."""

    support: str
    depth_m: float
    start_day: float
    ramp_days: float

    def __post_init__(self) -> None:
        if self.support not in SUPPORTS:
            raise ConfigError(f"scour event support {self.support!r}: choose {', '.join(SUPPORTS)}")
        if not (math.isfinite(self.depth_m) and 0 < self.depth_m <= 6):
            raise ConfigError(f"scour event depth {self.depth_m:g} m: must be in (0, 6]")
        if not (math.isfinite(self.start_day) and self.start_day >= 0):
            raise ConfigError(f"scour event start day {self.start_day:g}: must be ≥ 0")
        if not (math.isfinite(self.ramp_days) and self.ramp_days >= 0):
            raise ConfigError(f"scour event ramp {self.ramp_days:g} days: must be ≥ 0")

    @classmethod
    def parse(cls, text: str) -> ScourEvent:
        parts = text.split(":")
        if len(parts) != 4:
            raise ConfigError(f"--scour-event {text!r}: expected SUPPORT:DEPTH_M:START_DAY:RAMP_DAYS")
        try:
            depth, start, ramp = (float(x) for x in parts[1:])
        except ValueError:
            raise ConfigError(
                f"--scour-event {text!r}: DEPTH_M, START_DAY and RAMP_DAYS must be numbers"
            ) from None
        return cls(parts[0], depth, start, ramp)  # its own errors name the bad field

    def depth_at(self, t_days: float) -> float:
        if t_days <= self.start_day:
            return 0.0
        if self.ramp_days == 0:
            return self.depth_m
        return self.depth_m * min(1.0, (t_days - self.start_day) / self.ramp_days)

    def day_reaches(self, depth_m: float) -> float | None:
        if depth_m > self.depth_m:
            return None
        return self.start_day + self.ramp_days * depth_m / self.depth_m

    def scour(self, t_days: float) -> ScourState:
        return ScourState(**{self.support: round(self.depth_at(t_days), 4)})


@dataclass(frozen=True)
class CampaignConfig:
    site: SiteConfig
    days: int
    seed: int
    start_day_of_year: float = 0.0
    windows_per_day: int = 8
    event: ScourEvent | None = None
    train_days: float = 28.0
    noise_density_ug: float = 1.0
    """Every accelerometer, µg/√Hz (the sensors' study: sub-metre scour needs ≤ 1)."""
    thermometer_sigma_c: float = 0.1
    thermometer_resolution_c: float = 0.0625
    """A 12-bit digital thermometer's step (0.0625 °C)."""
    library_passes: int = 24
    library_seed: int | None = None
    """Seed of the departure library's passes (None: the campaign's seed)."""
    compensation: str = SITE_COMPENSATION
    """The default model; every model of ``compensate.MODELS`` is decided and reported."""
    false_alarm_rate: float = SITE_FALSE_ALARM_RATE
    """Per window: two windows in a row (``persist``) each beyond the 1e-3 quantile. Residuals of
    consecutive windows correlate (r ≈ 0.36 on tuning seed 101: the weather the model misses), so
    the Gaussian 1e-6 × 2920 windows is a floor, not the rate; 1e-4 gave 10 false alerts there."""
    persist: int = SITE_PERSIST
    locate_after_found: bool = True
    """False: once an alert has named the event's support at its full depth (or 1 m), later alarms
    are counted but not located — every delay is known by then, and each location is an inversion
    (≈ 1 s); what the multi-campaign study uses."""

    def __post_init__(self) -> None:
        if self.days < 1:
            raise ConfigError(f"days = {self.days}: must be ≥ 1")
        if not 1 <= self.windows_per_day <= 200:
            raise ConfigError(f"windows_per_day = {self.windows_per_day}: must be in [1, 200]")
        if not 1 <= self.train_days < self.days:
            raise ConfigError(f"train_days = {self.train_days:g}: must be in [1, days = {self.days})")
        if not 0 <= self.start_day_of_year < 365:
            raise ConfigError(f"start_day_of_year = {self.start_day_of_year:g}: must be in [0, 365)")
        if not 0 < self.noise_density_ug <= 1e4:
            raise ConfigError(f"noise_density_ug = {self.noise_density_ug:g}: must be in (0, 1e4]")
        if self.compensation not in MODELS:
            raise ConfigError(f"compensation {self.compensation!r}: choose {', '.join(MODELS)}")
        if self.event is not None and self.event.start_day < self.train_days:
            raise ConfigError(
                f"the scour event starts on day {self.event.start_day:g}, inside the training period"
                f" (train_days {self.train_days:g}): the locator would learn the scour as healthy"
            )
        if self.library_passes < 4:
            raise ConfigError(f"library_passes = {self.library_passes}: must be ≥ 4")


@dataclass(frozen=True)
class WindowJob:
    index: int
    t_days: float
    e_ratio: float
    frozen: FrozenGround
    scour: ScourState
    library_index: int
    noise_seed: int
    centres_hz: tuple[tuple[str, float], ...]
    """Band centres per mode (empty: the learning bands)."""
    test_plan: bool


@dataclass
class WindowOutcome:
    index: int
    estimates: list[ModalEstimate | None]
    """Plan order (``locate.PLAN``); None where not identified or not asked."""
    true_hz: dict[str, float] = field(default_factory=dict)
    """The world's M1–M6 of the day (labelled modes; the first window of a day only)."""
    error: str = ""


def window_times(config: CampaignConfig) -> list[float]:
    """W window times per day (departures of a truck that left the bridge ringing), seeded."""
    times: list[float] = []
    for d in range(config.days):
        rng = np.random.default_rng([config.seed, 14, d])
        times += sorted((d + rng.uniform(0.0, 1.0, config.windows_per_day)).tolist())
    return times


def graph_scenario(config: CampaignConfig, interval_s: float = 600.0) -> dict[str, Any]:
    """This campaign as a scenario the graph plays (``scourwatch run``): one VBI pass per window, at
    the window's time (random speed, road, truck load, seeded), the event's scour in force, the
    campaign's site, weather seed and thermometers, its training windows as the baseline."""
    times = window_times(config)
    rng = np.random.default_rng([config.seed, 17])
    passes: list[dict[str, Any]] = []
    for t in times:
        p: dict[str, Any] = {
            "day": round(t, 5),
            "speed_kmh": round(float(rng.uniform(30, 100)), 1),
            "road_class": str(rng.choice(["A", "B", "C"])),
            "seed": int(rng.integers(2**31)),
            "mass_factor": round(float(rng.uniform(0.8, 1.2)), 3),
        }
        depth = config.event.depth_at(round(t, 5)) if config.event is not None else 0.0
        if depth > 0:
            p["scour"] = {config.event.support: round(depth, 4)}  # type: ignore[union-attr]
        passes.append(p)
    site = {
        **dataclasses.asdict(config.site),
        "start_day_of_year": config.start_day_of_year,
        "days": config.days,
        "seed": config.seed,
        "thermometers": {
            "sigma_c": config.thermometer_sigma_c,
            "resolution_c": config.thermometer_resolution_c,
            "interval_s": interval_s,
        },
    }
    return {
        "seed": config.seed,
        "site": site,
        "noise_density_ug": config.noise_density_ug,
        "baseline_passes": sum(t < config.train_days for t in times),
        "passes": passes,
    }


def departure_library(
    config: CampaignConfig, workers: int | None = None, scheduler: str | None = None
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The bridge's state as ``library_passes`` real VBI passes leave it (design bridge, healthy)."""
    key = (config.seed if config.library_seed is None else config.library_seed, config.library_passes)
    if key in _LIBRARIES:
        return _LIBRARIES[key]
    rng = np.random.default_rng([key[0], 15])
    specs = [
        PassSpec(
            float(rng.uniform(30, 100)),
            str(rng.choice(["A", "B", "C"])),
            int(rng.integers(2**31)),
            ScourState(),
            float(rng.uniform(0.8, 1.2)),
        )
        for _ in range(config.library_passes)
    ]
    _LIBRARIES[key] = parallel.map_list(_departure, specs, workers, scheduler)
    return _LIBRARIES[key]


_LIBRARIES: dict[tuple[int, int], list[tuple[np.ndarray, np.ndarray]]] = {}
"""Libraries this process has built (a study's campaigns on one library seed share one)."""


def _departure(spec: PassSpec) -> tuple[np.ndarray, np.ndarray]:
    u0, v0, _ = Pass(spec).departure_state()
    return u0, v0


_BASES: dict[tuple[Any, ...], ModalBasis] = {}


def _basis(job: WindowJob) -> ModalBasis:
    """The window's modes: solved per (frozen layer, scour) at the E ratio of the nearest point of
    a grid of step 2 × ``E_RATIO_RESOLVE`` and perturbed from there (≤ ±0.4 %: error ≤ 4e-6) —
    on a grid, not from whichever window a worker saw first, so a result does not depend on how
    the days were shared out between workers."""
    step = 2.0 * E_RATIO_RESOLVE
    e0 = round(round(job.e_ratio / step) * step, 10)
    key = (job.frozen, job.scour, e0)
    cached = _BASES.get(key)
    if cached is None:
        if len(_BASES) > 64:
            _BASES.clear()
        cached = modal_basis(_bridge(dataclasses.replace(job, e_ratio=e0)), job.scour)
        _BASES[key] = cached
    return cached.with_e_ratio(job.e_ratio / e0)


def _bridge(job: WindowJob) -> BridgeConfig:
    b = BridgeConfig()
    f = dataclasses.replace(b.factors, deck_E_factor=job.e_ratio, substructure_E_factor=job.e_ratio)
    return dataclasses.replace(b, factors=f, frozen=job.frozen)


def _plan_locator(job: WindowJob, reference_hz: dict[str, float]) -> tuple[Locator, list[int]]:
    plan = PLAN
    if job.test_plan:
        plan = tuple(m for m in PLAN if Baseline.key(m.sensor, m.mode) in TEST_PLAN_KEYS)
    learnt = dict(job.centres_hz) or None
    loc = Locator(reference_hz, LocatorConfig(), plan=plan, learnt_hz=learnt)
    index = [PLAN.index(m) for m in plan]
    return loc, index


DayTask = tuple[list[WindowJob], float, dict[str, float], list[tuple[np.ndarray, np.ndarray]]]


def identify_day(args: DayTask) -> list[WindowOutcome]:
    """One day's windows in a worker: free decay from the departure states each window drew,
    accelerometer noise, identification (one BLAS thread: the same result on any worker)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        return _identify_day(args)


def _identify_day(args: DayTask) -> list[WindowOutcome]:
    jobs, density, reference_hz, library = args
    out = []
    for k, job in enumerate(jobs):
        res = WindowOutcome(job.index, [None] * len(PLAN))
        try:
            basis = _basis(job)
            u0, v0 = library[job.library_index]
            accel = free_decay(basis, u0, v0, round(WINDOW_S * FS) + 1, FS)
            windows = {}
            for j, name in enumerate(("S1", "S2", "S3", "S4")):
                noise = SensorNoise(SensorSpec(density), job.noise_seed + j).draw(accel.shape[0])
                windows[name] = accel[:, j] + noise
            loc, index = _plan_locator(job, reference_hz)
            found = loc.identify_all(windows, FS)
            for i, e in zip(index, found, strict=True):
                res.estimates[i] = e
            if k == 0:
                res.true_hz = labelled_frequencies(assemble(_bridge(job), job.scour))
        except Exception as exc:  # a failed window is reported, never dropped silently
            res.error = f"{type(exc).__name__}: {exc}"
        out.append(res)
    return out


def thermometer_readings(config: CampaignConfig, weather: Weather) -> list[tuple[float, float, float]]:
    """(t days, air °C, deck °C) every 10 minutes as the thermometers report them: σ noise, then
    the resolution's rounding; seeded. The record starts ``SPIN_UP_DAYS`` before the campaign: a
    locator installed in spring must know the winter behind it (seed 211 started on 1 April with
    the abutments still frozen: trained on the thaw without that record, 51 false alerts)."""
    t = np.arange(-float(SPIN_UP_DAYS), config.days, 1.0 / 144.0)
    spec = ThermometerSpec(config.thermometer_sigma_c, config.thermometer_resolution_c)
    air, deck = read_thermometers(spec, weather, t, config.seed)
    return list(zip(t.tolist(), air.tolist(), deck.tolist(), strict=True))


def conditions_at(readings: list[tuple[float, float, float]], times: list[float]) -> list[Conditions]:
    th = Thermometers()
    out: list[Conditions] = []
    i = 0
    for t in times:
        while i < len(readings) and readings[i][0] <= t:
            th.add(*readings[i])
            i += 1
        c = th.conditions(t)
        if c is None:
            raise ValueError(f"no thermometer reading before the window at {t:.3f} d")
        out.append(c)
    return out


def _decide(
    config: CampaignConfig,
    model: str,
    reference_hz: dict[str, float],
    outcomes: list[WindowOutcome],
    conds: list[Conditions],
    n_train: int,
    locate: bool = True,
) -> tuple[Locator, list[dict[str, Any]]]:
    """Every window through one locator in time order; ``locate`` False: count alarms only (the
    comparison models: an uncompensated year alarms thousands of times, each an inversion)."""
    loc = Locator(
        reference_hz,
        LocatorConfig(
            baseline_passes=n_train,
            false_alarm_rate=config.false_alarm_rate,
            persist=config.persist,
            locate=locate,
            update_model=locate,
        ),
        compensation=Compensation(model),
    )
    alarm_run = 0
    rows = []
    ev = config.event
    found_by = None
    if locate and ev is not None and not config.locate_after_found:
        found_by = ev.day_reaches(min(1.0, ev.depth_m))
    for o, c in zip(outcomes, conds, strict=True):
        if o.error:
            rows.append({"t": c.time_days, "error": o.error})
            continue
        r = loc.decide(o.estimates, c)
        if found_by is not None and c.time_days >= found_by and config.event.support in r.supports:  # type: ignore[union-attr]
            loc.config = dataclasses.replace(loc.config, locate=False)
            found_by = None
        alarm_run = alarm_run + 1 if r.alarm else 0
        rows.append(
            {
                "t": c.time_days,
                "learning": r.learning,
                "z": r.z_scores,
                "shift": r.shifts_percent,
                "alarm": r.alarm,
                "alarm_persisted": alarm_run >= config.persist,
                "supports": r.supports,
                "candidates": r.candidates,
                "depths_m": r.depths_m,
                "undecided": r.undecided or r.undetermined,
                "threshold_z": r.threshold_z,
            }
        )
    return loc, rows


def run_campaign(
    config: CampaignConfig,
    workers: int | None = None,
    progress: Callable[[str], None] | None = None,
    scheduler: str | None = None,
) -> dict[str, Any]:
    """Everything ``results.json`` and the report need (the decisions of every model)."""
    say = progress or (lambda _: None)
    t0 = time.perf_counter()
    weather = simulate_weather(config.site, config.days, config.seed, config.start_day_of_year)
    times = window_times(config)
    conds = conditions_at(thermometer_readings(config, weather), times)
    reference_hz = dict(labelled_frequencies(assemble(BridgeConfig())))
    say(f"weather: {config.days} days on {config.site.name}, {len(times)} windows; departure library…")
    library = departure_library(config, workers, scheduler)
    jobs = _window_jobs(config, weather, times, len(library))
    t_lib = time.perf_counter() - t0
    # Phase 1: training windows (learning bands) until the locator has its training windows.
    n_train = sum(
        1 for t, c in zip(times, conds, strict=True) if t < config.train_days and not c.frost_possible
    )
    if n_train < 8:
        raise ValueError(
            f"only {n_train} training windows in the first {config.train_days:g} days without frost:"
            " train longer or start outside the freeze"
        )
    end_train = next(i for i, t in enumerate(times) if t >= config.train_days)
    outcomes: list[WindowOutcome | None] = [None] * len(times)
    done = _identify(jobs[:end_train], config, reference_hz, library, workers, scheduler, say, "training")
    for o in done:
        outcomes[o.index] = o
    # Fit the default model on them, then every later window in the bands it predicts.
    later = _in_predicted_bands(
        jobs[end_train:], conds[end_train:], _trained(reference_hz, n_train, done, conds)
    )
    for o in _identify(later, config, reference_hz, library, workers, scheduler, say, "campaign"):
        outcomes[o.index] = o
    final = [o for o in outcomes if o is not None]
    t_ident = time.perf_counter() - t0 - t_lib
    decisions, summaries = {}, {}
    from threadpoolctl import threadpool_limits

    for model in MODELS:
        with threadpool_limits(1):  # a multi-threaded BLAS rounds the inversion differently run to run
            loc, rows = _decide(
                config, model, reference_hz, final, conds, n_train, locate=model == config.compensation
            )
        decisions[model] = rows
        summaries[model] = loc.compensation.summary() if loc.compensation else {}
    wall = time.perf_counter() - t0
    return {
        "config": config,
        "weather": weather,
        "times": times,
        "conditions": conds,
        "outcomes": final,
        "decisions": decisions,
        "fits": summaries,
        "n_train": n_train,
        "timing_s": {"library": t_lib, "identification": t_ident, "total": wall},
    }


def _window_jobs(
    config: CampaignConfig, weather: Weather, times: list[float], n_library: int
) -> list[WindowJob]:
    """Every window's job: the bridge's state then (E, frost, scour) and its seeded departure."""
    rng = np.random.default_rng([config.seed, 17])
    lib = rng.integers(0, n_library, len(times))
    jobs = []
    for i, t in enumerate(times):
        scour = config.event.scour(t) if config.event else ScourState()
        job = WindowJob(i, t, weather.e_factor(t), weather.frozen(t), scour, int(lib[i]),
                        int(rng.integers(2**31)), (), False)  # fmt: skip
        jobs.append(job)
    return jobs


def _trained(
    reference_hz: dict[str, float], n_train: int, done: list[WindowOutcome], conds: list[Conditions]
) -> Locator:
    """The default model (hinge-lag) fitted on the training windows."""
    trainer = Locator(
        reference_hz, LocatorConfig(baseline_passes=n_train), compensation=Compensation("hinge-lag")
    )
    for o, c in zip(done, conds[: len(done)], strict=True):
        if not o.error:
            trainer.decide(o.estimates, c)
    comp = trainer.compensation
    assert comp is not None
    if not comp.fitted:
        raise ValueError("the training windows did not fit a compensation (too few identified)")
    return trainer


def _in_predicted_bands(jobs: list[WindowJob], conds: list[Conditions], trainer: Locator) -> list[WindowJob]:
    """The later windows, each searched around the frequencies the trained model predicts then."""
    comp = trainer.compensation
    assert comp is not None
    later = []
    for job, c in zip(jobs, conds, strict=True):
        centres = {}
        for m in PLAN:
            if m.mode in centres:
                continue
            f = comp.predict_hz(Baseline.key(m.sensor, m.mode), c)
            if f is not None:
                centres[m.mode] = f
        for mode, f in (trainer.learnt_hz or {}).items():
            centres.setdefault(mode, f)
        later.append(dataclasses.replace(job, centres_hz=tuple(sorted(centres.items())), test_plan=True))
    return later


def _identify(
    jobs: list[WindowJob],
    config: CampaignConfig,
    reference_hz: dict[str, float],
    library: list[tuple[np.ndarray, np.ndarray]],
    workers: int | None,
    scheduler: str | None,
    say: Callable[[str], None],
    what: str,
) -> list[WindowOutcome]:
    by_day: dict[int, list[WindowJob]] = {}
    for j in jobs:
        by_day.setdefault(math.floor(j.t_days), []).append(j)
    args = [(js, config.noise_density_ug, reference_hz, library) for js in by_day.values()]
    t0 = time.perf_counter()
    parts = parallel.map_list(
        identify_day, args, workers, scheduler, lambda k: _tick(say, what, k, len(args), t0)
    )
    return [o for part in parts for o in part]


def _tick(say: Callable[[str], None], what: str, k: int, n: int, t0: float) -> None:
    if k == n or k % max(1, n // 10) == 0:
        say(f"{what}: {k}/{n} days identified ({time.perf_counter() - t0:.0f} s)")
