"""A study: randomised passes through the graph's cores, no ROS (its configuration, the passes
drawn, each pass simulated, sensed and identified, the runners that spread them, results saved)."""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from bridge_model.config import SOIL_PROFILES, BridgeConfig, ConfigError, Factors, ScourState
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
        if self.passes < 1:
            raise ConfigError(f"passes = {self.passes}: must be ≥ 1")
        if self.baseline_passes < 2:
            raise ConfigError(f"baseline_passes = {self.baseline_passes}: must be ≥ 2")
        if self.truth not in TRUTH_MODES:
            raise ConfigError(f"truth = {self.truth!r}: choose {' or '.join(TRUTH_MODES)}")
        if self.bridges < 1:
            raise ConfigError(f"bridges = {self.bridges}: must be ≥ 1")
        if not 0.0 <= self.healthy_share < 1.0:
            raise ConfigError(f"healthy_share = {self.healthy_share}: must be in [0, 1)")
        if self.departures not in DEPARTURE_SOURCES:
            raise ConfigError(f"departures = {self.departures!r}: choose {' or '.join(DEPARTURE_SOURCES)}")
        if not 0.0 <= self.location_log10_odds <= 50.0:
            raise ConfigError(f"location_log10_odds = {self.location_log10_odds:g}: must be in [0, 50]")
        if not (self.noise_density_ug == 0.0 or 0.0 < self.noise_density_ug <= 1e5):
            raise ConfigError(
                f"noise_density_ug = {self.noise_density_ug:g}: must be a density in (0, 1e5] µg/√Hz"
            )
        try:
            SensorSpec(self.noise_density_ug)  # its checks
            AxleDetectorConfig(self.axle_jitter_s)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None

    @property
    def n_bridges(self) -> int:
        return self.bridges if self.truth == "random" else 1
        bad = set(self.locations) - set(LOCATIONS)
        if bad:
            raise ConfigError(f"unknown locations {sorted(bad)}: choose from {', '.join(LOCATIONS)}")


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
    loc = study_locator(config, "pencil", update_model=False)
    for r in baseline:
        if not r.error:
            loc.decide(r.estimates["pencil"])
    return dict(loc.learnt_hz or design_frequencies_hz())


def study_locator(config: StudyConfig, method: str, update_model: bool = True) -> Locator:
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
