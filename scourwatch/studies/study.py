"""The randomised study: how small a scour the graph's own cores locate, and how often they cry wolf.

Every pass runs the very code the nodes run (VBI core → seeded noise → departure detector →
identification), in worker processes or on a Dask cluster. Workers only identify; the decisions
(baseline, alarm, inversion) are taken afterwards in pass order in this process, so the result is
the same whichever runner did the work and in whichever order the passes finished.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import scipy.stats

from bridge_model.config import SOIL_PROFILES, BridgeConfig, Factors, ScourState
from bridge_model.fem.bridge import assemble
from bridge_model.fem.modes import summarise
from bridge_model.names import LOCATIONS as ALL_LOCATIONS
from bridge_model.names import SENSOR_NAMES, SUPPORTS
from locator_node.buffer import window_start
from locator_node.identify import ModalEstimate, decimate_causal, fft_peak, free_decay_mode
from locator_node.locate import PLAN, Locator, LocatorConfig
from scour_sim_node.config import PassSpec
from scour_sim_node.reference import reference_power
from scour_sim_node.vbi import Pass
from scourwatch.studies import parallel
from sensor_nodes.axle import AxleDetectorConfig, axle_departure
from sensor_nodes.offline import sensor_windows
from sensor_nodes.physics import SensorSpec

LOCATIONS = ALL_LOCATIONS
DEPTHS_M = (0.5, 1.0, 2.0, 5.0)
DEPARTURE_SOURCES = ("accelerometers", "axle")
TRUTH_MODES = ("design", "random")
Truth = tuple[float, float, float, float, str]
"""A study bridge: soil, deck E, substructure E and mass factors, soil profile (``Factors``)."""
DESIGN_TRUTH: Truth = (1.0, 1.0, 1.0, 1.0, "original")
FS = 1000.0


@dataclass(frozen=True)
class StudyConfig:
    passes: int = 200
    """Randomised test passes (on top of the healthy baseline passes)."""
    seed: int = 0
    baseline_passes: int = 30
    speed_kmh: tuple[float, float] = (30.0, 100.0)
    roads: tuple[str, ...] = ("A", "B", "C")
    snr: tuple[float, float] = (5.0, 20.0)
    mass_factor: tuple[float, float] = (0.8, 1.2)
    locations: tuple[str, ...] = LOCATIONS
    depths_m: tuple[float, ...] = DEPTHS_M
    false_alarm_rate: float = 0.001
    local_floor_percent: float = 0.2
    """See LocatorConfig.local_floor_percent."""
    location_log10_odds: float = LocatorConfig.location_log10_odds
    """See LocatorConfig.location_log10_odds."""
    model_error: float = 0.03
    """See LocatorConfig.model_error."""
    ssi: bool = True
    """Also identify with pyoma2's SSI-cov (when installed) for the comparison table."""
    truth: str = "design"
    """'design': every pass on the design model itself, depths on the 0.5 m grid. 'random': the
    field is not the model (SPEC §9) — ``bridges`` bridges drawn from the ranges below, each with
    its own baseline (``baseline_passes`` each), depths half on the grid, half continuous."""
    bridges: int = 10
    """Bridges drawn in 'random' mode (one in 'design' mode)."""
    soil_factor: tuple[float, float] = (0.8, 1.25)
    E_factor: tuple[float, float] = (0.9, 1.1)
    """Deck and substructure, drawn apart."""
    bridge_mass_factor: tuple[float, float] = (0.95, 1.05)
    continuous_depths_m: tuple[float, float] = (0.25, 5.0)
    seeds_line: str = ""
    """The report's seed sentence, from the seed ledger as it stood before this run
    (``scourwatch.studies.provenance.freshness``; empty: not checked)."""
    healthy_share: float = 0.3
    """'random' mode: share of the test passes drawn healthy (the others spread over the scoured
    locations), so false alarms are measured on ≥ 300 of 1000."""
    noise_density_ug: float = 0.0
    """Every channel's noise density, µg/√Hz (sensor_nodes.physics); 0: each pass's SNR as before."""
    departures: str = "accelerometers"
    """Where windows start: each sensor's own detected departure, or the axle detector's."""
    axle_jitter_s: float = AxleDetectorConfig().jitter_s
    """The axle detector's timing error σ (its departures are reported in every study)."""
    compare_methods: bool = True
    """Also identify by FFT peaks (the comparison table); a sweep, which decides by the pencil
    alone, leaves it out."""

    def __post_init__(self) -> None:
        if self.passes < 1 or self.baseline_passes < 2:
            raise ValueError("passes must be ≥ 1 and baseline_passes ≥ 2")
        if self.truth not in TRUTH_MODES:
            raise ValueError(f"truth = {self.truth!r}: choose {' or '.join(TRUTH_MODES)}")
        if self.bridges < 1:
            raise ValueError(f"bridges = {self.bridges}: must be ≥ 1")
        if not 0.0 <= self.healthy_share < 1.0:
            raise ValueError(f"healthy_share = {self.healthy_share}: must be in [0, 1)")
        if self.departures not in DEPARTURE_SOURCES:
            raise ValueError(f"departures = {self.departures!r}: choose {' or '.join(DEPARTURE_SOURCES)}")
        SensorSpec(self.noise_density_ug)  # its checks
        AxleDetectorConfig(self.axle_jitter_s)

    @property
    def n_bridges(self) -> int:
        return self.bridges if self.truth == "random" else 1
        bad = set(self.locations) - set(LOCATIONS)
        if bad:
            raise ValueError(f"unknown locations {sorted(bad)}: choose from {', '.join(LOCATIONS)}")


@dataclass(frozen=True)
class Job:
    index: int
    role: str
    """'baseline' (healthy, teaches the locator) or 'test'."""
    speed_kmh: float
    road_class: str
    mass_factor: float
    snr: float
    seed: int
    location: str
    depths_m: tuple[float, float, float]
    """Truth, per support (lhs, pier, rhs)."""
    bridge: int = 0
    truth: Truth = DESIGN_TRUTH
    continuous: bool = False
    """Depth drawn from the continuous range (not the 0.5/1/2/5 m table)."""
    reference_hz: tuple[tuple[str, float], ...] = ()
    """The bands' centres the bridge's baseline learnt (test passes; empty: learning bands)."""
    noise_density_ug: float = 0.0
    """Every channel's noise density, µg/√Hz (0: white noise at ``snr``)."""
    departures: str = "accelerometers"
    axle_jitter_s: float = AxleDetectorConfig().jitter_s
    compare_methods: bool = True

    @property
    def bridge_config(self) -> BridgeConfig:
        soil, deck, sub, mass, profile = self.truth
        return BridgeConfig().with_factors(Factors(soil, deck, sub, mass, profile))

    @property
    def spec(self) -> PassSpec:
        return PassSpec(
            self.speed_kmh, self.road_class, self.seed, ScourState(*self.depths_m), self.mass_factor
        )


def draw_bridges(config: StudyConfig) -> list[Truth]:
    """The study's bridges: the design model, or ``bridges`` drawn from SPEC §9's uncertainties."""
    if config.truth == "design":
        return [DESIGN_TRUTH]
    rng = np.random.default_rng([config.seed, 12])
    out: list[Truth] = []
    for _ in range(config.bridges):
        soil, deck, sub = (
            float(rng.uniform(*config.soil_factor)),
            float(rng.uniform(*config.E_factor)),
            float(rng.uniform(*config.E_factor)),
        )
        mass = float(rng.uniform(*config.bridge_mass_factor))
        profile = SOIL_PROFILES[int(rng.integers(0, 2))]
        out.append((round(soil, 4), round(deck, 4), round(sub, 4), round(mass, 4), profile))
    return out


def draw_jobs(config: StudyConfig) -> list[Job]:
    """The study's passes: every bridge's baseline passes first (healthy), then the randomised
    test passes, each on a bridge drawn at random."""
    rng = np.random.default_rng(config.seed)
    bridges = draw_bridges(config)
    random_truth = config.truth == "random"
    scoured = [loc for loc in config.locations if loc != "none"]

    def depth() -> tuple[float, bool]:
        if random_truth and rng.random() < 0.5:
            return round(float(rng.uniform(*config.continuous_depths_m)), 3), True
        return float(rng.choice(config.depths_m)), False

    jobs = []
    n_base = config.baseline_passes * len(bridges)
    for i in range(n_base + config.passes):
        role = "baseline" if i < n_base else "test"
        bridge = i // config.baseline_passes if role == "baseline" else int(rng.integers(0, len(bridges)))
        if role == "baseline":
            location = "none"
        elif random_truth and "none" in config.locations and scoured:
            location = "none" if rng.random() < config.healthy_share else str(rng.choice(scoured))
        else:
            location = str(rng.choice(config.locations))
        depths = [0.0, 0.0, 0.0]
        continuous = False
        if location in SUPPORTS:
            depths[SUPPORTS.index(location)], continuous = depth()
        elif location == "several":
            chosen = rng.choice(3, size=int(rng.integers(2, 4)), replace=False)
            uniform = bool(rng.integers(0, 2))  # half like the paper's case D (one depth), half mixed
            d0, continuous = depth()
            for k in chosen:
                depths[int(k)] = d0 if uniform else depth()[0]
        jobs.append(
            Job(
                index=i,
                role=role,
                speed_kmh=round(float(rng.uniform(*config.speed_kmh)), 2),
                road_class=str(rng.choice(config.roads)),
                mass_factor=round(float(rng.uniform(*config.mass_factor)), 3),
                snr=round(float(rng.uniform(*config.snr)), 2),
                seed=int(rng.integers(0, 2**31)),
                location=location,
                depths_m=(depths[0], depths[1], depths[2]),
                bridge=bridge,
                truth=bridges[bridge],
                continuous=continuous,
                noise_density_ug=config.noise_density_ug,
                departures=config.departures,
                axle_jitter_s=config.axle_jitter_s,
                compare_methods=config.compare_methods,
            )
        )
    return jobs


@dataclass
class JobResult:
    job: Job
    estimates: dict[str, list[ModalEstimate | None]] = field(default_factory=dict)
    """method → per tracked mode of the PLAN: its estimate, or None where none was found."""
    departure_error_s: dict[str, float] = field(default_factory=dict)
    """Per sensor: its own detected − true departure, s (sensors that found none are absent)."""
    fused_departure_error_s: float | None = None
    """The locator's rule over the sensors (``locator_node.buffer.window_start``) − truth, s (None:
    none found)."""
    axle_departure_error_s: float | None = None
    """The axle detector's departure − truth, s."""
    error: str = ""
    wall_s: float = 0.0


def _ssi_cov(
    x: np.ndarray,
    fs: float,
    band: tuple[float, float],
    fs_target: float,
    window_s: float,
    target_hz: float,
    orders: tuple[int, ...],
) -> ModalEstimate | None:
    """pyoma2's SSI-cov on the same window, decimated the same way: the pole nearest the reference
    in the band, median over the same orders (the independent reference of SPEC §4)."""
    import logging

    from pyoma2.functions import ssi  # optional 'study' extra

    logging.getLogger(ssi.__name__).setLevel(logging.WARNING)
    ssi.trange = range  # its per-order progress bar, once per window, would drown ours

    y, fs_d = decimate_causal(x[: round(window_s * fs) + 1], fs, fs_target)
    br = max(orders) + 2  # one channel: the shifted observability matrix needs > ordmax rows
    H, _ = ssi.build_hank(y[None, :], y[None, :], br, "cov")
    ordmax = max(orders)
    obs, A, C, _ = ssi.SSI_fast(H, br, ordmax)  # pyoma2 types obs as an array; it is a list per order
    Fn, *_ = ssi.SSI_poles(obs, A, C, ordmax, 1.0 / fs_d, HC=True, xi_max=0.2)  # type: ignore[arg-type]
    picks = []
    for o in orders:
        col = Fn[:, o] if o < Fn.shape[1] else np.array([])
        col = col[np.isfinite(col) & (col >= band[0]) & (col <= band[1])]
        if col.size:
            picks.append(float(col[np.argmin(abs(col - target_hz))]))
    return ModalEstimate(float(np.median(picks)), math.nan, 1.0, "ssi") if picks else None


def run_job(job: Job, ssi: bool = True) -> JobResult:
    """One pass through the graph's cores; identification only (no baseline needed).

    BLAS runs on one thread here whatever the runner: several worker processes must not fight
    over the cores, and a multi-threaded SVD may round differently, so results would depend on
    where a pass ran.
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        return _run_job(job, ssi)


def _run_job(job: Job, ssi: bool) -> JobResult:

    t0 = time.perf_counter()
    out = JobResult(job)
    try:
        p = Pass(job.spec, bridge=job.bridge_config)
        r = p.run()
        ref = design_frequencies_hz()
        learnt = dict(job.reference_hz) or None
        sensors = [s.name for s in p.sim.sensors]
        specs = None
        if job.noise_density_ug > 0:
            specs = {s: SensorSpec(job.noise_density_ug) for s in sensors}
        sensed = sensor_windows(r.accel, sensors, job.snr, job.seed, FS, reference_power(), specs)
        for s, sw in sensed.items():
            if sw.departure_index is not None:
                out.departure_error_s[s] = sw.departure_index / FS - r.departure_time
        found_at = [sw.departure_index for sw in sensed.values() if sw.departure_index is not None]
        if found_at:
            out.fused_departure_error_s = window_start(found_at, FS) / FS - r.departure_time
        axle = axle_departure(p.axle_crossings(), AxleDetectorConfig(job.axle_jitter_s), job.seed)
        if axle is not None:
            out.axle_departure_error_s = axle - r.departure_time
        windows = {}
        if job.departures == "axle":
            if axle is not None:
                i0 = max(0, round(axle * FS))
                windows = {s: sw.noisy[i0:] for s, sw in sensed.items()}
        else:
            windows = {s: sw.window for s, sw in sensed.items() if sw.window is not None}
        pencil = Locator(ref, LocatorConfig(), learnt_hz=learnt)
        out.estimates["pencil"] = list(pencil.identify_all(windows, FS))
        seen = {m.mode: e.frequency_hz for m, e in zip(PLAN, out.estimates["pencil"], strict=True) if e}
        if job.compare_methods:
            loc = Locator(ref, LocatorConfig(method="fft"), learnt_hz=learnt)
            out.estimates["fft"] = list(loc.identify_all(windows, FS))
            # The paper's method: the largest bin of the window's spectrum, no interpolation — in the
            # pencil's own bands, with its exclusions (where it found them in this window).
            plain: list[ModalEstimate | None] = []
            for m in PLAN:
                band, exclude = pencil.bands(m, seen)
                x = windows.get(m.sensor)
                plain.append(None if x is None else fft_peak(x[: round(32 * FS)], FS, band, False, exclude))
            out.estimates["fft_plain"] = plain
        if ssi and _have_pyoma2():
            ssi_est: list[ModalEstimate | None] = []
            for m in PLAN:
                band, _ = pencil.bands(m, seen)
                f0 = (pencil.learnt_hz or ref)[m.mode]
                x = windows.get(m.sensor)
                ssi_est.append(
                    None if x is None else _ssi_cov(x, FS, band, m.fs_hz, m.window_s, f0, m.orders)
                )
            out.estimates["ssi"] = ssi_est
    except Exception as exc:  # a failed pass is reported, never silently dropped
        out.error = f"{type(exc).__name__}: {exc}"
    out.wall_s = time.perf_counter() - t0
    return out


def _have_pyoma2() -> bool:
    try:
        import pyoma2  # noqa: F401
    except ImportError:
        return False
    return True


_REF: dict[str, float] = {}


def design_frequencies_hz() -> dict[str, float]:
    if not _REF:
        _REF.update(summarise(assemble(BridgeConfig())).frequencies_hz)
    return _REF


# -- runners -------------------------------------------------------------------------------------
Runner = Callable[[list[Job], bool], Iterator[JobResult]]


def local_runner(workers: int | None = None) -> Runner:
    """Jobs in this process or in forked one-BLAS-thread workers (``parallel.imap``)."""

    def run(jobs: list[Job], ssi: bool) -> Iterator[JobResult]:
        return parallel.imap(functools.partial(run_job, ssi=ssi), jobs, workers)

    return run


def dask_runner(address: str) -> Runner:
    """Jobs on a Dask distributed scheduler (optional 'cluster' extra)."""

    def run(jobs: list[Job], ssi: bool) -> Iterator[JobResult]:
        return parallel.imap(functools.partial(run_job, ssi=ssi), jobs, scheduler=address)

    return run


def run_study(config: StudyConfig, runner: Runner | None = None, progress: bool = True) -> list[JobResult]:
    """All the study's passes, in pass order (whatever order the runner finished them in).

    Two phases, as on a real bridge: the baseline passes (searched with the learning bands), then
    the test passes, each identified in the bands its bridge's baseline learnt.
    """
    from scourwatch.studies.progress import progress as bar_for

    jobs = draw_jobs(config)
    runner = runner or local_runner()
    results: dict[int, JobResult] = {}
    baseline = [j for j in jobs if j.role == "baseline"]
    with bar_for(len(jobs), "study passes", "passes", disable=not progress) as bar:
        for r in runner(baseline, config.ssi):
            results[r.job.index] = r
            bar.update(1)
        learnt = {b: _learnt_reference(config, [results[j.index] for j in baseline if j.bridge == b])
                  for b in range(config.n_bridges)}  # fmt: skip
        tests = [
            dataclasses.replace(j, reference_hz=tuple(sorted(learnt[j.bridge].items())))
            for j in jobs
            if j.role == "test"
        ]
        for r in runner(tests, config.ssi):
            results[r.job.index] = r
            bar.update(1)
    return [results[j.index] for j in jobs]


def _learnt_reference(config: StudyConfig, baseline: list[JobResult]) -> dict[str, float]:
    """Where one bridge's baseline (the pencil's) puts the bands."""
    loc = _locator(config, "pencil", update_model=False)
    for r in baseline:
        if not r.error:
            loc.decide(r.estimates["pencil"])
    return dict(loc.learnt_hz or design_frequencies_hz())


def _locator(config: StudyConfig, method: str, update_model: bool = True) -> Locator:
    return Locator(
        design_frequencies_hz(),
        LocatorConfig(
            baseline_passes=config.baseline_passes,
            false_alarm_rate=config.false_alarm_rate,
            method=method,
            local_floor_percent=config.local_floor_percent,
            model_error=config.model_error,
            location_log10_odds=config.location_log10_odds,
            update_model=update_model,
        ),
    )


# -- decisions -----------------------------------------------------------------------------------
@dataclass
class Outcome:
    job: Job
    location: str
    supports: list[str]
    depths_m: dict[str, float]
    depth_sigma_m: dict[str, float]
    confidence: float
    z_scores: dict[str, float]
    shifts_percent: dict[str, float]
    error: str = ""
    undecided: str = ""
    """Why the locator gave no decision, or why its alarm was no alert (``WindowResult.undecided``)."""
    located_without_m6: bool | None = None
    """0.5 m at the pier only: located again with M6 withheld (does M6 carry the location?)."""
    fitted: dict[str, float] = field(default_factory=dict)
    """The factors the locator's model update found for this pass's bridge."""
    runner_up: list[str] = field(default_factory=list)
    log10_odds: float = math.nan
    """log10 odds of the named set (or the best candidate) against ``runner_up``."""
    candidates: list[list[str]] = field(default_factory=list)
    """Location undetermined: the sets the alert was between."""
    depth_sigma_parts_m: dict[str, tuple[float, float]] = field(default_factory=dict)
    """Per support: the fit's own σ and the soil conventions' spread (WindowResult's)."""

    @property
    def scoured(self) -> set[str]:
        return {s for s, d in zip(SUPPORTS, self.job.depths_m, strict=True) if d > 0}

    @property
    def alerted(self) -> bool:
        return self.location not in ("none", "error")

    @property
    def names_unscoured(self) -> bool:
        """The worst failure: the alert sends someone to a support that is not scoured."""
        return bool(set(self.supports) - self.scoured)

    @property
    def correct(self) -> bool:
        return self.location == self.job.location and (
            self.location != "several"
            or set(self.supports) == {s for s, d in zip(SUPPORTS, self.job.depths_m, strict=True) if d > 0}
        )


def decide(
    results: list[JobResult], config: StudyConfig, method: str = "pencil", workers: int | None = None
) -> list[Outcome]:
    """Per bridge: its baseline from its healthy passes (and the model updated to it), then each
    of its test passes through the locator's decision. Bridges are independent, so they are
    decided in parallel (fork); the outcomes come back in pass order."""
    by_bridge: dict[int, list[JobResult]] = {}
    for r in results:
        by_bridge.setdefault(r.job.bridge, []).append(r)
    parts = parallel.map_list(_decide_bridge, [(rs, config, method) for rs in by_bridge.values()], workers)
    outcomes = [o for part in parts for o in part]
    return sorted(outcomes, key=lambda o: o.job.index)


def _decide_bridge(args: tuple[list[JobResult], StudyConfig, str]) -> list[Outcome]:
    results, config, method = args
    loc = _locator(config, method)

    def found(r: JobResult) -> list[ModalEstimate | None]:
        return r.estimates[method]

    outcomes = []
    for r in results:
        if r.error:
            if r.job.role == "test":
                outcomes.append(Outcome(r.job, "error", [], {}, {}, 0.0, {}, {}, r.error))
            continue
        if r.job.role == "baseline":
            loc.decide(found(r))
            continue
        loc.reset_persistence()  # passes of the study are independent bridges in time
        res = loc.decide(found(r))
        without_m6 = None
        if r.job.location == "pier" and not r.job.continuous and r.job.depths_m[1] == 0.5:
            blind = [None if m.mode == "M6" else e for m, e in zip(PLAN, found(r), strict=True)]
            loc.reset_persistence()
            without_m6 = loc.decide(blind).location == "pier"
        outcomes.append(
            Outcome(
                r.job,
                res.location,
                res.supports,
                res.depths_m,
                res.depth_sigma_m,
                res.confidence,
                res.z_scores,
                res.shifts_percent,
                undecided=res.undecided or res.undetermined,
                located_without_m6=without_m6,
                fitted=dict(loc.update.factors) if loc.update else {},
                runner_up=list(res.runner_up),
                log10_odds=res.log10_odds,
                candidates=[list(c) for c in res.candidates],
                depth_sigma_parts_m=dict(res.depth_sigma_parts_m),
            )
        )
    return outcomes


CONTINUOUS_BINS_M: tuple[tuple[float, float], ...] = ((0.25, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, 5.0))


def _depth_stats(errors: list[tuple[float, float]]) -> dict[str, float]:
    """Unclipped depth error (estimate − truth, m) and the coverage of the reported ±1σ."""
    if not errors:
        return {"n": 0}
    e = np.array([x for x, _ in errors])
    sg = np.array([y for _, y in errors])
    a = np.abs(e)
    return {
        "n": int(e.size),
        "rmse_m": float(np.sqrt(np.mean(e**2))),
        "bias_m": float(np.mean(e)),
        "median_abs_m": float(np.median(a)),
        "p90_abs_m": float(np.percentile(a, 90)),
        "within_0.25m": float(np.mean(a <= 0.25)),
        "coverage_1sigma": float(np.mean(a <= np.nan_to_num(sg))),
    }


def summary(outcomes: list[Outcome]) -> dict[str, Any]:
    """The numbers the issues ask for: detection per depth and location, false alarms, depth error."""
    by: dict[str, dict[str, list[bool]]] = {}
    cont: dict[str, list[bool]] = {}
    mixed: list[bool] = []
    healthy = [o for o in outcomes if o.job.location == "none" and o.location != "error"]
    for o in outcomes:
        if o.job.location == "none" or o.location == "error":
            continue
        scoured = {d for d in o.job.depths_m if d > 0}
        if len(scoured) > 1:
            mixed.append(o.correct)  # several supports at different depths: reported apart
            continue
        d = scoured.pop()
        if o.job.continuous:
            for lo, hi in CONTINUOUS_BINS_M:
                if lo <= d < hi or (hi == CONTINUOUS_BINS_M[-1][1] and d == hi):
                    cont.setdefault(f"{lo:g}–{hi:g} m", []).append(o.correct)
            cont.setdefault("all", []).append(o.correct)
            continue
        by.setdefault(f"{d:g}", {}).setdefault(o.job.location, []).append(o.correct)
    errors: dict[str, list[tuple[float, float]]] = {"all": []}
    for o in outcomes:
        if o.correct and o.job.location != "none":
            for s, d in zip(SUPPORTS, o.job.depths_m, strict=True):
                if d > 0:
                    pair = (o.depths_m.get(s, 0.0) - d, o.depth_sigma_m.get(s, math.nan))
                    errors["all"].append(pair)
                    errors.setdefault(o.job.truth[4], []).append(pair)
    rates = {
        d: {
            loc: {"n": len(v), "located": int(sum(v)), "rate": sum(v) / len(v)}
            for loc, v in sorted(m.items())
        }
        for d, m in sorted(by.items(), key=lambda kv: float(kv[0]))
    }
    per_depth = {
        d: {
            "n": sum(x["n"] for x in m.values()),
            "rate": sum(x["located"] for x in m.values()) / max(1, sum(x["n"] for x in m.values())),
        }
        for d, m in rates.items()
    }
    stats = _depth_stats(errors["all"])
    pier05 = [o.located_without_m6 for o in outcomes if o.located_without_m6 is not None]
    pier05_with = [o.correct for o in outcomes if o.located_without_m6 is not None]
    fa = sum(o.location != "none" for o in healthy)
    fa_lo, fa_hi = clopper_pearson(fa, len(healthy)) if healthy else (math.nan, math.nan)
    alerts = [o for o in outcomes if o.alerted]
    wrong = sum(o.names_unscoured for o in alerts)
    wrong_ci = clopper_pearson(wrong, len(alerts)) if alerts else (math.nan, math.nan)
    return {
        "alerts": len(alerts),
        "alerts_naming_unscoured": wrong,
        "alerts_naming_unscoured_ci95": list(wrong_ci),
        "alerts_undetermined": sum(o.location == "undetermined" for o in alerts),
        "test_passes": len(outcomes),
        "errors": sum(o.location == "error" for o in outcomes),
        "healthy_passes": len(healthy),
        "false_alarms": fa,
        "false_alarm_rate": fa / max(1, len(healthy)),
        "false_alarm_ci95": [fa_lo, fa_hi],
        "located": rates,
        "located_per_depth": per_depth,
        "located_continuous": {
            k: {"n": len(cont[k]), "located": int(sum(cont[k])), "rate": sum(cont[k]) / len(cont[k])}
            for k in [f"{lo:g}–{hi:g} m" for lo, hi in CONTINUOUS_BINS_M] + ["all"]
            if k in cont
        },
        "mixed_depths": {
            "n": len(mixed),
            "located": int(sum(mixed)),
            "rate": sum(mixed) / max(1, len(mixed)),
        },
        "pier_0.5m_with_and_without_M6": {
            "n": len(pier05),
            "with_M6": int(sum(pier05_with)),
            "without_M6": int(sum(pier05)),
        },
        "depth_error": {k: _depth_stats(v) for k, v in errors.items()},
        "depth_within_0.25m": stats.get("within_0.25m", math.nan),
        "depth_abs_error_median_m": stats.get("median_abs_m", math.nan),
        "depth_cases": stats["n"],
    }


def departure_spread(results: list[JobResult]) -> dict[str, float]:
    """Detected − true departure time over every pass and sensor, s: the distribution the README
    quotes (percentiles), and the share of sensor windows with a departure found."""
    e = np.array([v for r in results if not r.error for v in r.departure_error_s.values()])
    windows = sum(len(SENSOR_NAMES) for r in results if not r.error)
    if not e.size:
        return {"n": 0, "found_share": 0.0}
    p = np.percentile(e, [1, 5, 50, 95, 99])
    return {
        "n": int(e.size),
        "found_share": float(e.size / max(1, windows)),
        "min_s": float(e.min()),
        "p1_s": float(p[0]),
        "p5_s": float(p[1]),
        "median_s": float(p[2]),
        "p95_s": float(p[3]),
        "p99_s": float(p[4]),
        "max_s": float(e.max()),
    }


DEPARTURE_TOLERANCE_S = 0.3
"""A departure dated within this of the truth counts as found (issue 13)."""
DEPARTURE_FOUND_MIN = 0.95
"""Share of passes whose departure must be found within the tolerance at 25 µg/√Hz (issue 13)."""


def departure_detection(results: list[JobResult]) -> dict[str, Any]:
    """Per pass: the accelerometers' departure (the locator's median over the sensors that found
    one), the axle detector's, and each sensor's own — found at all, within ±0.3 s, the errors."""
    rs = [r for r in results if not r.error]

    def stats(errors: list[float | None]) -> dict[str, float]:
        e = np.array([x for x in errors if x is not None], dtype=float)
        n = len(errors)
        within = int(np.sum(np.abs(e) <= DEPARTURE_TOLERANCE_S))
        return {
            "n": n,
            "found": int(e.size),
            "within_tolerance": within,
            "within_share": within / max(1, n),
            "median_s": float(np.median(e)) if e.size else math.nan,
            "p95_abs_s": float(np.percentile(np.abs(e), 95)) if e.size else math.nan,
        }

    return {
        "tolerance_s": DEPARTURE_TOLERANCE_S,
        "accelerometers": stats([r.fused_departure_error_s for r in rs]),
        "axle": stats([r.axle_departure_error_s for r in rs]),
        "per_sensor": {s: stats([r.departure_error_s.get(s) for r in rs]) for s in SENSOR_NAMES},
    }


@dataclass
class SweepPoint:
    """One noise density of a sweep: the study at that density, decided."""

    noise_density_ug: float
    results: list[JobResult]
    outcomes: list[Outcome]

    def summary(self) -> dict[str, Any]:
        s = summary(self.outcomes)
        return {
            "noise_density_ug": self.noise_density_ug,
            "located_per_depth": s["located_per_depth"],
            "located_continuous": s["located_continuous"],
            "healthy_passes": s["healthy_passes"],
            "false_alarms": s["false_alarms"],
            "false_alarm_ci95": s["false_alarm_ci95"],
            "depth_error": s["depth_error"].get("all", {}),
            "departures": departure_detection(self.results),
        }


def run_sweep(
    config: StudyConfig,
    densities: list[float],
    runner: Runner | None = None,
    progress: bool = True,
    workers: int | None = None,
) -> list[SweepPoint]:
    """The same passes (same seed: same speeds, roads, trucks, depths, noise seeds) at each noise
    density on every channel, each with its own baseline: which accelerometer a bridge needs. The
    passes of every density first, then the decisions, one density per process (each is one
    bridge's sequence, serial within)."""
    configs = [
        dataclasses.replace(config, noise_density_ug=d, compare_methods=False, ssi=False) for d in densities
    ]
    runs = []
    for cfg in configs:
        if progress:
            print(f"noise density {cfg.noise_density_ug:g} µg/√Hz", flush=True)
        runs.append(run_study(cfg, runner, progress=progress))
    decided = parallel.map_list(_decide_point, list(zip(runs, configs, strict=True)), workers)
    return [SweepPoint(c.noise_density_ug, r, o) for c, r, o in zip(configs, runs, decided, strict=True)]


def _decide_point(args: tuple[list[JobResult], StudyConfig]) -> list[Outcome]:
    results, config = args
    return decide(results, config, workers=1)


METHODS = ("pencil", "ssi", "fft", "fft_plain")


@lru_cache(maxsize=64)
def clean_truth(truth: Truth = DESIGN_TRUTH) -> tuple[float, ...]:
    """Each tracked mode's frequency in one bridge's simulated signal itself: the pencil on a
    noise-free healthy pass from the true departure (the integrator's own period elongation
    included), searched with the learning bands."""
    job = Job(0, "baseline", 60.0, "A", 1.0, 10.0, 0, "none", (0.0, 0.0, 0.0), truth=truth)
    p = Pass(PassSpec(60.0, "A", 0), bridge=job.bridge_config)
    r = p.run()
    i0 = int(np.ceil(r.departure_time * FS))
    windows = {s.name: r.accel[i0:, j] for j, s in enumerate(p.sim.sensors)}
    found = Locator(design_frequencies_hz(), LocatorConfig()).identify_all(windows, FS)
    return tuple(math.nan if e is None else e.frequency_hz for e in found)


def scatter_table(results: list[JobResult]) -> dict[str, dict[str, float]]:
    """Per tracked mode and method on the healthy test windows: scatter (std) and RMS error against
    the noise-free truth of each pass's own bridge, both % of it. RMS error is the fair measure
    for plain FFT peaks, which land on the same bin every time (no scatter) yet up to half a bin off."""

    healthy = [r for r in results if not r.error and r.job.location == "none" and r.job.role == "test"]
    truths = {r.job.truth: clean_truth(r.job.truth) for r in healthy}
    design = clean_truth(DESIGN_TRUTH)
    table: dict[str, dict[str, float]] = {}
    for k, m in enumerate(PLAN):
        row: dict[str, float] = {
            "truth_hz": design[k] if len(truths) != 1 else next(iter(truths.values()))[k]
        }
        for method in METHODS:
            v = np.array(
                [
                    (e.frequency_hz - truths[r.job.truth][k]) / truths[r.job.truth][k]
                    for r in healthy
                    if method in r.estimates and (e := r.estimates[method][k]) is not None
                ]
            )
            ok = v.size > 2
            row[method] = float(100 * np.std(v, ddof=1)) if ok else math.nan
            row[f"{method}_rmse"] = float(100 * np.sqrt(np.mean(v**2))) if ok else math.nan
            row[f"{method}_n"] = int(v.size)
        table[f"{m.mode}@{m.sensor}"] = row
    return table


# -- verdicts ------------------------------------------------------------------------------------
LOCATED_TARGETS: dict[str, float] = {"5": 1.0, "1": 0.99, "0.5": 0.95}
"""Located share wanted per depth (issue 6), on the design model."""
RANDOM_LOCATED_TARGETS: dict[str, float] = {"1": 0.95, "0.5": 0.85}
"""Located share wanted per depth when the field is not the model (issue 12)."""
DEPTH_RMSE_MAX_M: dict[str, float] = {"original": 0.3, "all": 0.6}
"""Unclipped depth RMSE wanted (issue 12): the original profile, and over both."""
COVERAGE_1SIGMA: tuple[float, float] = (0.60, 0.75)
"""Share of located depths within their reported ±1σ (a Gaussian gives 68 %)."""
FALSE_ALARM_MAX = 0.01
WRONG_SUPPORT_MAX = 0.01
"""Most alerts that may name a support that is not scoured (the worst failure: an inspector sent to
the wrong support)."""
"""Largest observed false-alarm share of the healthy test passes."""
DEPTH_WITHIN_MIN = 0.9
"""Least share of located supports whose depth is within ±0.25 m."""
FFT_RMSE_RATIO_MIN = 10.0
"""The pencil's RMS error at least this many times below plain FFT peak picking's."""
SSI_SCATTER_RATIO_MAX = 2.0
"""The pencil's scatter at most this many times pyoma2 SSI-cov's."""
DECIDING = ("M1@S2", "M4@S1", "M5@S3", "M6@S4")
"""The observations the locator decides with (the other M1s are fallbacks)."""


@dataclass(frozen=True)
class Verdict:
    target: str
    wanted: str
    measured: str
    met: bool | None
    """None: reported, not a target."""
    undecided: str = ""
    """Set when the point estimate misses the target but the passes cannot tell (the target lies
    inside the 95 % interval): the verdict is 'too few passes', not 'no'."""


def _rate_verdict(target: str, want: float, k: int, n: int, measured: str, at_most: bool = False) -> Verdict:
    """A target on a binomial rate (k of n): at least ``want`` (or at most, ``at_most``)."""
    rate = k / n
    met = rate <= want if at_most else rate >= want
    lo, hi = clopper_pearson(k, n)
    wanted = f"{'≤' if at_most else '≥'} {100 * want:g} %"
    if not met and lo <= want <= hi:
        return Verdict(
            target, wanted, measured, False, f"too few to tell: 95 % CI {100 * lo:.1f}–{100 * hi:.1f} %"
        )
    return Verdict(target, wanted, measured, met)


def _method_ratios(
    table: dict[str, dict[str, float]],
) -> tuple[list[tuple[float, str]], list[tuple[float, str]]]:
    """Per deciding mode: plain FFT's RMSE over the pencil's, and the pencil's scatter over SSI's."""
    decided = {k: row for k, row in table.items() if k in DECIDING}
    fft = [(row["fft_plain_rmse"] / row["pencil_rmse"], k) for k, row in decided.items()]
    ssi = [(row["pencil"] / row["ssi"], k) for k, row in decided.items()]
    return [x for x in fft if math.isfinite(x[0])], [x for x in ssi if math.isfinite(x[0])]


def _over_seeds(worst: dict[int, tuple[float, str]], fmt: str) -> str:
    """'worst 6.5× (M6@S4) on seed 5102; over seeds 5101, 5102, 5103: 6.5–12.3×'."""
    seeds = sorted(worst)
    values = [worst[s][0] for s in seeds]
    spread = f"{min(values):{fmt}}–{max(values):{fmt}}×"
    return (
        f"over seeds {', '.join(map(str, seeds))}: {spread} (worst mode per seed: "
        + ", ".join(f"{worst[s][0]:{fmt}}× {worst[s][1]}" for s in seeds)
        + ")"
    )


def verdicts(
    summ: dict[str, Any],
    table: dict[str, dict[str, float]],
    truth: str = "design",
    other_tables: dict[int, dict[str, dict[str, float]]] | None = None,
    seed: int = 0,
) -> list[Verdict]:
    """Each target of the study judged on its numbers (``summary``, ``scatter_table``); the method
    comparisons over this seed and ``other_tables`` (other seeds' scatter tables) together."""
    out = []
    for d, want in (RANDOM_LOCATED_TARGETS if truth == "random" else LOCATED_TARGETS).items():
        got = summ["located_per_depth"].get(d)
        if got:
            k = round(got["rate"] * got["n"])
            out.append(
                _rate_verdict(
                    f"{d} m located", want, k, got["n"], f"{100 * got['rate']:.1f} % ({k}/{got['n']})"
                )
            )
    out += _wrong_support_verdict(summ)
    mx = summ["mixed_depths"]
    if mx["n"]:
        out.append(
            Verdict(
                "several supports at different depths (beyond the issue's cases)",
                "–",
                f"{100 * mx['rate']:.1f} % ({mx['located']}/{mx['n']})",
                None,
            )
        )
    fa_k, fa_n = summ["false_alarms"], summ["healthy_passes"]
    if fa_n:
        lo, hi = clopper_pearson(fa_k, fa_n)
        measured = (
            f"{100 * summ['false_alarm_rate']:.1f} % ({fa_k}/{fa_n}; 95 % CI {100 * lo:.1f}–{100 * hi:.1f} %)"
        )
        out.append(_rate_verdict("false alarms", FALSE_ALARM_MAX, fa_k, fa_n, measured, at_most=True))
    cont = summ.get("located_continuous", {}).get("all")
    if cont:
        out.append(
            Verdict(
                "continuous depths U(0.25, 5) m located",
                "–",
                f"{100 * cont['rate']:.1f} % ({cont['located']}/{cont['n']})",
                None,
            )
        )
    if truth == "random":
        for profile, want in DEPTH_RMSE_MAX_M.items():
            st = summ["depth_error"].get(profile, {"n": 0})
            if st["n"]:
                which = "both profiles" if profile == "all" else f"{profile} profile"
                out.append(
                    Verdict(
                        f"depth RMSE, unclipped ({which})",
                        f"≤ {want:g} m",
                        f"{st['rmse_m']:.3f} m over {st['n']} supports (median |e| "
                        f"{st['median_abs_m']:.3f}, 90th pct {st['p90_abs_m']:.3f} m)",
                        st["rmse_m"] <= want,
                    )
                )
        st = summ["depth_error"]["all"]
        if st["n"]:
            lo, hi = COVERAGE_1SIGMA
            out.append(
                Verdict(
                    "located depths within their reported ±1σ",
                    f"{100 * lo:g}–{100 * hi:g} %",
                    f"{100 * st['coverage_1sigma']:.1f} % of {st['n']}",
                    lo <= st["coverage_1sigma"] <= hi,
                )
            )
    if summ["depth_cases"] and truth == "design":
        dw, nd = summ["depth_within_0.25m"], summ["depth_cases"]
        measured = (
            f"{100 * dw:.1f} % of {nd} supports (median error {summ['depth_abs_error_median_m']:.3f} m)"
        )
        out.append(_rate_verdict("depth within ±0.25 m", DEPTH_WITHIN_MIN, round(dw * nd), nd, measured))
    return out + _method_verdicts({seed: table, **(other_tables or {})})


def _wrong_support_verdict(summ: dict[str, Any]) -> list[Verdict]:
    """The share of alerts that named a support that was not scoured (the worst failure)."""
    n_alerts = summ.get("alerts", 0)
    if not n_alerts:
        return []
    k = summ["alerts_naming_unscoured"]
    lo, hi = summ["alerts_naming_unscoured_ci95"]
    measured = (
        f"{100 * k / n_alerts:.1f} % ({k}/{n_alerts}; 95 % CI {100 * lo:.1f}–{100 * hi:.1f} %;"
        f" {summ['alerts_undetermined']} alerts undetermined)"
    )
    target = "alerts naming an unscoured support"
    return [_rate_verdict(target, WRONG_SUPPORT_MAX, k, n_alerts, measured, at_most=True)]


def _method_verdicts(tables: dict[int, dict[str, dict[str, float]]]) -> list[Verdict]:
    """The pencil against plain FFT and SSI-cov, judged on the worst mode of every seed's table."""
    out = []
    ratios = {s: _method_ratios(t) for s, t in tables.items()}
    modes = ", ".join(DECIDING)
    fft_worst = {s: min(f) for s, (f, _) in ratios.items() if f}
    ssi_worst = {s: max(x) for s, (_, x) in ratios.items() if x}
    if fft_worst:
        out.append(
            Verdict(
                f"pencil error ≥ {FFT_RMSE_RATIO_MIN:g}× below plain FFT peak picking (RMSE)",
                modes,
                _over_seeds(fft_worst, ".1f"),
                min(v for v, _ in fft_worst.values()) >= FFT_RMSE_RATIO_MIN,
            )
        )
    if ssi_worst:
        out.append(
            Verdict(
                f"pencil scatter within {SSI_SCATTER_RATIO_MAX:g}× of pyoma2 SSI-cov's",
                modes,
                _over_seeds(ssi_worst, ".2f") + " of SSI's",
                max(v for v, _ in ssi_worst.values()) <= SSI_SCATTER_RATIO_MAX,
            )
        )
    return out


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact binomial confidence interval of k successes in n."""
    if n == 0:
        return math.nan, math.nan
    a = (1 - level) / 2
    lo = 0.0 if k == 0 else float(scipy.stats.beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(scipy.stats.beta.ppf(1 - a, k + 1, n - k))
    return lo, hi


# -- the paper's Fig. 13 from simulated signals ----------------------------------------------------

FIG13_MODES = ("M1", "M2", "M3", "M4", "M5", "M6")
OWN_SENSOR = {"M4": "S1", "M5": "S3", "M6": "S4"}


def fig13_change(snr: float = 20.0, seed: int = 13) -> dict[str, dict[str, list[float]]]:
    """The paper's Fig. 13 from simulated signals: % change of M1–M6 at S1–S4, cases A–D at 5 m."""
    ref = design_frequencies_hz()
    cases = {
        "healthy": ScourState(),
        "A: LHS 5 m": ScourState(lhs=5.0),
        "B: pier 5 m": ScourState(pier=5.0),
        "C: RHS 5 m": ScourState(rhs=5.0),
        "D: all 5 m": ScourState(5.0, 5.0, 5.0),
    }
    sensors = SENSOR_NAMES

    def ident(x: np.ndarray, mode: str) -> float:
        f0 = ref[mode]
        if mode == "M1":
            e = free_decay_mode(x, FS, (0.6 * f0, 1.1 * f0), 16.0, 20.0, (12, 16, 20))
        elif mode in ("M2", "M3"):
            e = free_decay_mode(x, FS, (0.85 * f0, 1.04 * f0), 6.0, 50.0, (16, 20, 24))
        else:
            lo = 0.6 if mode != "M6" else 0.7
            ex = ((0.97 * ref["M3"], 1.03 * ref["M3"]),) if mode in ("M4", "M5") else ()
            e = free_decay_mode(x, FS, (lo * f0, 1.02 * f0), 1.5, 250.0, (24, 30, 36), exclude_hz=ex)
        return e.frequency_hz if e else math.nan

    found: dict[str, dict[str, list[float]]] = {}
    for name, scour in cases.items():
        r = Pass(PassSpec(60.0, "A", seed, scour)).run()
        found[name] = {}
        for s, sw in sensor_windows(r.accel, list(sensors), snr, seed, FS, reference_power()).items():
            w = sw.window if sw.window is not None else sw.noisy[-32000:]
            # A local mode is read only at its own support's sensor: elsewhere it is too weak to
            # tell from its neighbours (the paper's "small or zero" columns).
            found[name][s] = [ident(w, m) if OWN_SENSOR.get(m, s) == s else math.nan for m in FIG13_MODES]
    change = {
        name: {
            s: [100 * (a / b - 1) for a, b in zip(found[name][s], found["healthy"][s], strict=True)]
            for s in sensors
        }
        for name in list(cases)[1:]
    }
    return change


def save_results(results: list[JobResult], path: Path) -> None:
    """Every pass's job and identified modes, so decisions can be re-taken without re-simulating."""
    path.write_text(json.dumps([asdict(r) for r in results], default=float))


def load_results(path: Path) -> list[JobResult]:
    """What ``save_results`` wrote, as records again (decisions re-taken without re-simulating)."""
    out = []
    for d in json.loads(Path(path).read_text()):
        job = d.pop("job")
        job["depths_m"] = tuple(job["depths_m"])
        job["truth"] = tuple(job["truth"])  # JSON lists back to the tuples the jobs were (hashable)
        job["reference_hz"] = tuple(tuple(kv) for kv in job["reference_hz"])
        d["estimates"] = {
            method: [None if e is None else ModalEstimate.from_json(e) for e in found]
            for method, found in d["estimates"].items()
        }
        out.append(JobResult(Job(**job), **d))
    return out
