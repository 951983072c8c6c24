"""From free-vibration windows to modal estimates, a calibrated alarm, a location and a depth.

Which local mode moved says where (paper §4.3): M4 at S1 → LHS abutment, M5 at S3 → RHS abutment,
M6 at S4 → pier. M1 (global sway) rings for the whole window, so it is identified far more sharply
and moves for scour anywhere (0.8 % for 0.5 m at the pier): it raises the alarm for small scour,
and the inversion through the FE model's shift map (``depth.invert``) uses all four modes to say
which support(s) and how deep.

Alarm: M1's standardised shift beyond the threshold that the target false-alarm rate gives
(``baseline.threshold``; ``LocatorConfig.alarm_modes``); scour only lowers frequencies, so the test
is one-sided. The local modes then say where.
"""

from __future__ import annotations

import math
import re
from copy import deepcopy
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.stats
from numpy.typing import NDArray

from bridge_model.config import SOIL_PROFILES
from locator_node.baseline import Baseline, Score, threshold
from locator_node.bridge_plan import DECISION_MODES, BridgePlan, paper_plan
from locator_node.bridge_plan import PLAN as PLAN  # re-exported: the paper's plan, where it always was
from locator_node.bridge_plan import TrackedMode as TrackedMode
from locator_node.compensate import Compensation, Conditions
from locator_node.confirm import AlarmRun, claim
from locator_node.depth import Inversion, Observation, ShiftModel, invert
from locator_node.identify import ModalEstimate, fft_peak, free_decay_mode
from locator_node.shaped import JointFit, joint_fit, shaped_mode
from locator_node.update import ModelUpdate, fit_factors
from msgs_schema.records import location_of, odds_text, set_title

LEARNING_BAND = (0.7, 1.3)
"""While the baseline is learnt, every mode is searched this widely around the design model
(soil uncertain by tens of percent moves the local modes by ≈ 5 %); afterwards each band sits on
the frequency the baseline measured. Modes are told apart by the sensor that carries them and by
the energy rule of ``free_decay_mode``; an excluded neighbour is taken where this window found it."""
COINCIDENT = 0.01
"""Two local modes within 1 % of each other in one window are one pole."""
BASELINE_SCREEN = (0.95, 1.05)
"""When learning ends, a healthy window more than 5 % from its mode's baseline median is dropped:
healthy windows scatter by tenths of a percent, a misread pole by a neighbour's distance."""


@dataclass(frozen=True)
class LocatorConfig:
    baseline_passes: int = 3
    false_alarm_rate: float = 0.001
    """Target probability that a healthy window raises an alarm; sets the z threshold. 0.1 % keeps
    the measured rate under 1 % with margin (at 1 % the study measured 5/216, as it should)."""
    persist: int = 1
    """Consecutive alarming windows needed before an alert."""
    method: str = "pencil"
    """'pencil' (stabilised matrix pencil, default) or 'fft' (interpolated FFT peak, the comparison)."""
    model_error: float = 0.03
    """Relative error allowed on the FE model's predicted shifts in the inversion."""
    local_floor_percent: float = 0.2
    """σ floor (%) added to each local mode's shift in the inversion: interference from a
    neighbour that scour moved next to it, which the window's own σ cannot see (a phantom LHS
    when pier scour brings a mode next to M4). Chosen on the study's seed 0 (0, 0.1, 0.15, 0.2,
    0.3, 0.6 tried: 0.2 is the smallest that meets every target), verified on seed 1."""
    consistency_rate: float = 1e-4
    """Probability that the true scour state's fit χ² exceeds the consistency limit: an alarm whose
    best scour state fits worse than that is an identification problem, not scour."""
    alarm_modes: tuple[str, ...] = ("M1",)
    """Modes whose drop raises the alarm. M1 rings for the whole window (scatter ≈ 0.01 %) and any
    0.5 m of scour moves it ≥ 0.25 %; the local modes' scores have heavy tails (a weakly excited
    local mode merges with its neighbour: 5 false alarms in 62 healthy passes when they could
    alarm on their own), so they locate but never alarm: without M1 a window is not decided."""

    locate: bool = True
    """False: stop at the alarm, without the inversion (a comparison that only counts alarms)."""

    update_model: bool = True
    """Fit the design model to the healthy baseline (``locator_node.update``) and invert through
    the updated model; False: invert through the design model as it is."""

    location_log10_odds: float = 1.0
    """A support set is named only when the data favour it over its best rival (the best set in
    which a named support is not scoured) by at least 10^this to one; otherwise the alert says
    "location undetermined between" the two. Chosen on the study's tuning seed 5101 (1000 passes,
    677 alerts; docs/seeds.json): the smallest whole power of ten whose share of alerts naming an
    unscoured support has its 95 % upper bound below 1 % — 0 (no rule): 3/677, bound 1.29 %; 1:
    0/677, bound 0.54 %, with 0.5 m still located 88 % (2: 82 %). Reported on a fresh seed in
    docs/study/report.md."""

    depth_sigma_scale: float = 0.2
    """The depth's reported σ is the fit's own σ (Gauss–Newton covariance with every shift's σ and
    the model error) times this, combined with the soil conventions' spread (which healthy data
    cannot shrink, so it is never scaled). Unscaled, ± σ covered the truth for 97.7 % of 878 located
    depths on the tuning seed 5101: the 3 % model-error allowance that keeps the χ² test honest is
    no random error of one pass (the updated model is closer than that), and it widened σ about
    five-fold. 0.2 gives that seed 68.9 % (0.19 would give 68 %); the fresh seed's coverage is in
    docs/study/report.md."""

    def __post_init__(self) -> None:
        if self.baseline_passes < 2:
            raise ValueError(f"baseline_passes = {self.baseline_passes}: must be ≥ 2 (a scatter needs two)")
        if not 1e-12 <= self.false_alarm_rate < 0.5:
            raise ValueError(f"false_alarm_rate = {self.false_alarm_rate}: must be in [1e-12, 0.5)")
        if self.persist < 1:
            raise ValueError(f"persist = {self.persist}: must be ≥ 1")
        # A paper label (M…) must be one of its decision modes; another bridge's local modes are
        # named by its supports, and the Locator checks those against its plan.
        labels = [m for m in self.alarm_modes if re.fullmatch(r"M\d+", m)]
        if not self.alarm_modes or set(labels) - set(DECISION_MODES):
            raise ValueError(f"alarm_modes = {self.alarm_modes}: choose among {', '.join(DECISION_MODES)}")
        if self.method not in ("pencil", "fft"):
            raise ValueError(f"method = {self.method!r}: choose pencil or fft")
        if not 0.0 <= self.location_log10_odds <= 50.0:
            raise ValueError(f"location_log10_odds = {self.location_log10_odds}: must be in [0, 50]")
        if not 0.0 < self.depth_sigma_scale <= 10.0:
            raise ValueError(f"depth_sigma_scale = {self.depth_sigma_scale}: must be in (0, 10]")


@dataclass
class WindowResult:
    estimates: list[ModalEstimate]
    """One per tracked mode of the plan, same order (``valid`` False where not identified)."""
    learning: bool
    """True while the baseline is still being learnt (no alert can come from this window)."""
    supports: list[str] = field(default_factory=list)
    """Supports the inversion found scoured (empty: no alarm)."""
    shifts_percent: dict[str, float] = field(default_factory=dict)
    """The decision modes' shifts from the baseline, %."""
    confidence: float = 0.0
    sensors_used: list[str] = field(default_factory=list)
    depths_m: dict[str, float] = field(default_factory=dict)
    depth_sigma_m: dict[str, float] = field(default_factory=dict)
    depth_sigma_parts_m: dict[str, tuple[float, float]] = field(default_factory=dict)
    """Per support: (the fit's own σ, the soil conventions' spread) before ``depth_sigma_scale``."""
    z_scores: dict[str, float] = field(default_factory=dict)
    threshold_z: float = math.nan
    alarm: bool = False
    """Some decision mode beyond threshold in this window (an alert needs ``persist`` of these)."""
    undecided: str = ""
    """Why this window gave no decision although it could have (no alarm mode identified) or why
    an alarm gave no alert (shifts that no scour state explains); '' otherwise."""
    fit_chi2: float = math.nan
    """The inversion's goodness of fit (χ² of the best scour state, continuous depths)."""
    fit_dof: int = 0
    set_aside: str = ""
    """A local mode left out of the location because no scour state explains it with the others
    (mode@sensor and its shift), '' if none."""
    runner_up: list[str] = field(default_factory=list)
    """The named set's rival: the best set in which a named support is not scoured."""
    log10_odds: float = math.nan
    """log10 of the odds of the named set (or the best candidate) against ``runner_up``."""
    candidates: list[list[str]] = field(default_factory=list)
    """An alarm whose location is undetermined: the support sets it is between (best first);
    ``supports`` then stays empty, so no support is named."""
    undetermined: str = ""
    """Why the location of an alarm is undetermined ('' when located or no alarm)."""

    @property
    def location(self) -> str:
        return location_of(self.supports, self.candidates)

    @property
    def alerting(self) -> bool:
        """An alert comes of this window: scour located, or scour with its location undetermined."""
        return bool(self.supports or self.candidates)


class Locator:
    """Holds the baseline; ``process`` turns one pass's windows into estimates and a decision."""

    def __init__(
        self,
        reference_hz: dict[str, float],
        config: LocatorConfig | None = None,
        baseline: Baseline | None = None,
        plan: tuple[TrackedMode, ...] | None = None,
        shift_model: ShiftModel | None = None,
        learnt_hz: dict[str, float] | None = None,
        compensation: Compensation | None = None,
        bridge: BridgePlan | None = None,
    ) -> None:
        self.bridge = bridge or paper_plan()
        """The bridge watched: its supports, local modes and design model (default: the paper's)."""
        plan = self.bridge.tracked if plan is None else plan
        missing = {m.mode for m in plan} | {e for m in plan for e in m.exclude}
        missing -= set(reference_hz)
        if missing:
            raise ValueError(f"reference frequencies missing for {sorted(missing)}")
        self.config = config or LocatorConfig()
        unknown = set(self.config.alarm_modes) - set(self.bridge.decision_modes)
        if unknown:
            among = ", ".join(self.bridge.decision_modes)
            raise ValueError(f"alarm_modes = {self.config.alarm_modes}: choose among {among}")
        self.reference_hz = dict(reference_hz)
        """The design model's frequencies: where the learning bands are centred."""
        self.compensation = compensation
        """Frequencies learnt against the thermometers (None: the plain baseline's mean and scatter)."""
        self.baseline = baseline or Baseline()
        self.plan = plan
        self._given_model = shift_model
        """A shift model handed in (tests): used as it is, never updated."""
        self._shift_models: list[ShiftModel] | None = None if shift_model is None else [shift_model]
        self._alarm_run = 0
        self._run = AlarmRun()
        """The located claims of the current alarm run (``locator_node.confirm``)."""
        self.windows_learnt = max((self.baseline.count(m.sensor, m.mode) for m in plan), default=0)
        """Healthy windows taught so far (a mode missing from some of them does not prolong learning)."""
        self.learnt_hz: dict[str, float] | None = dict(learnt_hz) if learnt_hz else None
        """Where the bands sit once the baseline is learnt (its means); None while learning."""
        self.update: ModelUpdate | None = None
        self.screened: dict[str, list[float]] = {}
        """Baseline windows dropped when learning ended (mode@sensor → their frequencies, Hz)."""
        if self.baseline.model is not None:
            self.update = ModelUpdate.from_json(self.baseline.model)
        if self.learnt_hz is None and not self.learning():
            self._learnt()

    def _learnt(self) -> None:
        """The baseline is complete: centre the bands on it and fit the model to it."""
        learnt = dict(self.reference_hz)
        measured: dict[str, tuple[float, float]] = {}
        self.screened = {}
        for m in self.plan:
            dropped = self.baseline.screen(m.sensor, m.mode, *BASELINE_SCREEN)
            if dropped:
                self.screened[f"{m.mode}@{m.sensor}"] = dropped
        for m in self.plan:
            mu = self.baseline.mean(m.sensor, m.mode)
            if mu is not None and m.mode not in measured:
                learnt[m.mode] = mu
                measured[m.mode] = (mu, self.baseline.mean_sigma(m.sensor, m.mode))
        self.learnt_hz = learnt
        if self.compensation is not None and not self.compensation.fitted:
            keys = []
            for mode in self.bridge.decision_modes:
                keys += [Baseline.key(m.sensor, m.mode) for m in self.plan if m.mode == mode]
            self.compensation.fit(tuple(dict.fromkeys(keys)))
        if self.config.update_model and self.update is None and self._given_model is None:
            try:
                self.update = fit_factors(measured, design=self.bridge.config)
            except (ValueError, np.linalg.LinAlgError):
                self.update = None
            if self.update is not None:
                self.baseline.model = self.update.to_json()
        if self._given_model is None:
            self._shift_models = None  # built again from the update

    @property
    def shift_models(self) -> list[ShiftModel]:
        """The models the inversion compares: the updated model under each soil-profile
        convention (healthy data cannot choose one), or the design model without an update."""
        if self._shift_models is None:
            design = self.bridge.config
            if self.update is None or not self.config.update_model:
                self._shift_models = [ShiftModel(design)]
            else:
                self._shift_models = [
                    ShiftModel(self.update.bridge(design, soil_profile=p)) for p in SOIL_PROFILES
                ]
        return self._shift_models

    @property
    def shift_model(self) -> ShiftModel:
        return self.shift_models[0]

    def bands(
        self, m: TrackedMode, found: dict[str, float] | None = None
    ) -> tuple[tuple[float, float], tuple[tuple[float, float], ...]]:
        """Search band and excluded intervals (Hz) of a tracked mode: wide around the design model
        while learning, on the baseline's mean afterwards; ``found``: modes this window already
        identified (an excluded neighbour is taken there while learning)."""
        if self.learnt_hz is None:
            f0 = self.reference_hz[m.mode]
            wide = m.learning_band or LEARNING_BAND
            band = (wide[0] * f0, wide[1] * f0)
            centre = {e: (found or {}).get(e, self.reference_hz[e]) for e in m.exclude}
        else:
            f0 = self.learnt_hz[m.mode]
            band = (m.band[0] * f0, m.band[1] * f0)
            centre = {e: self.learnt_hz[e] for e in m.exclude}
        return band, tuple((0.97 * c, 1.03 * c) for c in centre.values())

    def identify(
        self, m: TrackedMode, x: NDArray[np.float64], fs: float, found: dict[str, float] | None = None
    ) -> ModalEstimate | None:
        band, exclude = self.bands(m, found)
        if self.config.method == "fft":
            return fft_peak(x[: round(32.0 * fs)], fs, band, exclude_hz=exclude)
        return free_decay_mode(x, fs, band, m.window_s, m.fs_hz, m.orders, exclude_hz=exclude)

    def identify_all(self, windows: dict[str, NDArray[np.float64]], fs: float) -> list[ModalEstimate | None]:
        """Every tracked mode of the plan from one pass's windows, in plan order (a mode found
        here is excluded from the bands of later modes that name it). On a bridge whose plan has
        shapes, a local mode is told by its shape over all the sensors (``shaped``)."""
        out: list[ModalEstimate | None] = []
        found: dict[str, float] = {}
        fitted: dict[tuple[float, float], JointFit | None] = {}
        for m in self.plan:
            if m.sensor not in windows:
                est = None
            elif self._by_shape(m, windows):
                est = self._shaped(m, windows, fs, found, fitted)
            else:
                est = self.identify(m, windows[m.sensor], fs, found)
            if est is not None and est.valid:
                found.setdefault(m.mode, est.frequency_hz)
            out.append(est)
        return out

    def _by_shape(self, m: TrackedMode, windows: dict[str, NDArray[np.float64]]) -> bool:
        """A local mode with a design shape seen by at least two of this window's sensors (the
        pencil method only)."""
        shape = self.bridge.shapes.get(m.mode) if m.support is not None else None
        return self.config.method == "pencil" and shape is not None and sum(s in windows for s in shape) >= 2

    def _shaped(
        self,
        m: TrackedMode,
        windows: dict[str, NDArray[np.float64]],
        fs: float,
        found: dict[str, float],
        fitted: dict[tuple[float, float], JointFit | None],
    ) -> ModalEstimate | None:
        """``m`` chosen by shape from one joint fit of every sensor per window (``fitted``).
        Other supports' local modes are not excluded from the band: the shape tells them apart."""
        key = (m.window_s, m.fs_hz)
        if key not in fitted:
            sensors = {s for shape in self.bridge.shapes.values() for s in shape}
            shown = {s: x for s, x in windows.items() if s in sensors}
            fitted[key] = joint_fit(shown, fs, m.window_s, m.fs_hz)
        fit = fitted[key]
        if fit is None:
            return None
        decks = tuple(e for e in m.exclude if e not in self.bridge.support_of)
        band, exclude = self.bands(replace(m, exclude=decks), found)
        return shaped_mode(m.mode, m.sensor, fit, self.bridge.shapes, band, exclude)

    def reset_persistence(self) -> None:
        """Forget the run of alarming windows (the study's passes are independent bridges in time)."""
        self._alarm_run = 0
        self._run.reset()

    def warm(self) -> None:
        """Each support's shift-versus-depth curves in every candidate model (a few seconds of
        eigen-solves), before the first alarm; nothing while the baseline (and so the model) is
        still being learnt."""
        if self.learning():
            return
        for model in self.shift_models:
            for support in self.bridge.supports:
                for mode in self.bridge.decision_modes:
                    model.curve(support, mode)

    def learning(self) -> bool:
        return self.windows_learnt < self.config.baseline_passes

    def _suspect(self, observed: dict[str, Observation], penalty: float) -> str | None:
        """The local mode without which the other shifts fit a scour state best (None: no local mode)."""
        best: tuple[float, str] | None = None
        for mode in observed:
            if mode in self.config.alarm_modes:
                continue
            rest = {m: o for m, o in observed.items() if m != mode}
            inv = invert(self.shift_models, rest, self.config.model_error, penalty=penalty)
            score = inv.chi2_fit / max(1, len(rest) - len(inv.supports))
            if best is None or score < best[0]:
                best = (score, mode)
        return None if best is None else best[1]

    def _frequency_of(self, mode: str, sc: Score) -> float:
        ref = (self.learnt_hz or self.reference_hz)[mode]
        return ref * (1.0 + sc.shift_percent / 100.0)

    def _same_pole(self, obs: dict[str, tuple[str, Score]], a: str, b: str) -> bool:
        fa, fb = self._frequency_of(a, obs[a][1]), self._frequency_of(b, obs[b][1])
        return abs(fa - fb) <= COINCIDENT * min(fa, fb)

    def _coincident(self, obs: dict[str, tuple[str, Score]]) -> tuple[str, str] | None:
        """Two local modes at one frequency this window (within 1 %): (the one that moved less to
        get there, the one that moved more), or None if no two coincide."""
        local = [m for m in obs if m in self.bridge.support_of]
        for i, a in enumerate(local):
            for b in local[i + 1 :]:
                if self._same_pole(obs, a, b):
                    sa, sb = abs(obs[a][1].shift_percent), abs(obs[b][1].shift_percent)
                    return (a, b) if sa < sb else (b, a)
        return None

    @property
    def alarm_run(self) -> int:
        """Consecutive alarming windows so far (an alert needs ``config.persist`` of them)."""
        return self._alarm_run

    def support_penalty(self) -> float:
        """χ² charged per scoured support in the inversion."""
        return float(scipy.stats.chi2.isf(self.config.false_alarm_rate, 1))

    def consistency_limit(self, dof: int) -> float:
        """Largest fit χ² of a scour state that still explains the shifts (inf without dof)."""
        if dof < 1:
            return math.inf
        return float(scipy.stats.chi2.isf(self.config.consistency_rate, dof))

    def threshold_z(self, dof: int, n_tests: int) -> float:
        return threshold(self.config.false_alarm_rate, n_tests, max(dof, 1), self.config.persist)

    def process(self, windows: dict[str, NDArray[np.float64]], fs: float) -> WindowResult:
        """``windows``: sensor → free vibration from the departure on (≥ the longest window_s)."""
        return self.decide(self.identify_all(windows, fs))

    def decide(self, found: list[ModalEstimate | None], conditions: Conditions | None = None) -> WindowResult:
        """Baseline update or alarm, location and depth from the plan's estimates (same order);
        ``conditions``: the thermometers at this window (needed with a compensation)."""
        learning = self.learning()
        comp = self.compensation
        if comp is not None and conditions is None:
            raise ValueError("a compensated locator needs the window's conditions (its thermometers)")
        values = {
            Baseline.key(m.sensor, m.mode): (e.frequency_hz, e.sigma_hz)
            for m, e in zip(self.plan, found, strict=True)
            if e is not None and e.valid
        }
        estimates, scores = self._scored(found, conditions, values, learning)
        used = sorted({e.sensor for e in estimates if e.valid})
        if learning:
            return self._learn(estimates, values, conditions, used)
        decision = self.bridge.decision_modes
        obs = self._observations(scores)
        # The alarm watches the alarm modes (M1, from whichever sensor sees it sharpest), each
        # against its own threshold: its t distribution has the dof of its own baseline. It never
        # falls back to the local modes, whose scores are heavy-tailed (a weakly excited local
        # mode merges with its neighbour): without an alarm mode the pass is not decided.
        watched = [m for m in self.config.alarm_modes if m in obs]
        z_star = {m: self.threshold_z(obs[m][1].dof, len(watched)) for m in watched}
        result = WindowResult(
            estimates,
            False,
            sensors_used=used,
            threshold_z=max(z_star.values(), default=math.nan),
            shifts_percent={m: obs[m][1].shift_percent for m in decision if m in obs},
            z_scores={m: obs[m][1].z for m in decision if m in obs},
        )
        if not watched:
            result.undecided = f"no {'/'.join(self.config.alarm_modes)} identified at any sensor: not decided"
            return result
        if comp is not None and conditions is not None and conditions.frost_possible:
            # Frozen abutments raise M4/M5 by tens of percent: no thermometer model covers a
            # freeze and its thaw, and frost cannot look like scour (it stiffens) but can hide it.
            self._alarm_run = 0
            result.undecided = (
                f"alarm suspended: the ground may be frozen (frost index {conditions.frost_index_cday:.0f}"
                f" °C·day, {min(conditions.days_since_frost, 99):.1f} d since frost)"
            )
            return result
        result.alarm = any(obs[m][1].z < -z_star[m] for m in watched)
        # Adding a support must buy as much χ² as one more free parameter would by chance only at
        # the alarm's target rate: the χ²(1) quantile (a likelihood-ratio test). The baseline's
        # own uncertainty is in every observation's σ already, so every candidate carries it alike
        # (the Student-t threshold at n − 1 dof charged ≈ 2000 per support at 3 baseline passes).
        penalty = self.support_penalty()
        self._alarm_run = self._alarm_run + 1 if result.alarm else 0
        if self._alarm_run == 0:
            self._run.reset()
        if not self.config.locate:
            return result
        if self._alarm_run >= self.config.persist:
            self._locate(result, obs, penalty)
            self._run.add(claim(result), self.config.persist)
            self._run.confirm(result, self.bridge.titles, self._m1_text(result))
        elif self._alarm_run:  # no alert yet: what this window alone says, for the run's confirmation
            probe, run = deepcopy(result), self._alarm_run
            self._locate(probe, obs, penalty)
            self._alarm_run = run  # a window no state explains still counts in the alarm's run
            self._run.add(claim(probe), self.config.persist)
        return result

    @staticmethod
    def _m1_text(result: WindowResult) -> str:
        return f"M1 {result.shifts_percent['M1']:+.2f} %" if "M1" in result.shifts_percent else "M1"

    def _scored(
        self,
        found: list[ModalEstimate | None],
        conditions: Conditions | None,
        values: dict[str, tuple[float, float]],
        learning: bool,
    ) -> tuple[list[ModalEstimate], dict[tuple[str, str], Score]]:
        """The plan's estimates named and, once learnt, scored against the (compensated) baseline."""
        comp = self.compensation
        compensated = (
            comp.scores(conditions, values) if comp is not None and comp.fitted and conditions else {}
        )
        estimates: list[ModalEstimate] = []
        scores: dict[tuple[str, str], Score] = {}
        for m, est in zip(self.plan, found, strict=True):
            if est is None:
                estimates.append(ModalEstimate.missing(m.mode, m.sensor))
                continue
            est = est.at(m.mode, m.sensor)
            if learning:
                sc = None
            elif comp is not None:
                sc = compensated.get(Baseline.key(m.sensor, m.mode)) if est.valid else None
            else:
                sc = self.baseline.score(m.sensor, m.mode, est.frequency_hz, est.sigma_hz)
            if sc is not None:
                scores[(m.mode, m.sensor)] = sc
                est = est.scored(sc.shift_percent, sc.z)
            estimates.append(est)
        return estimates, scores

    def _learn(
        self,
        estimates: list[ModalEstimate],
        values: dict[str, tuple[float, float]],
        conditions: Conditions | None,
        used: list[str],
    ) -> WindowResult:
        """A training window: into the baseline (and the compensation), unless the ground may be frozen."""
        comp = self.compensation
        if comp is not None and conditions is not None and not comp.add(conditions, values):
            return WindowResult(
                estimates,
                True,
                sensors_used=used,
                undecided=f"not trained on: the ground may be frozen (frost index"
                f" {conditions.frost_index_cday:.0f} °C·day)",
            )
        for e in estimates:
            if e.valid:
                self.baseline.add(e.sensor, e.mode, e.frequency_hz, e.sigma_hz)
        self.windows_learnt += 1
        if not self.learning():
            self._learnt()
        return WindowResult(estimates, True, sensors_used=used)

    def _observations(self, scores: dict[tuple[str, str], Score]) -> dict[str, tuple[str, Score]]:
        """One observation per decision mode: (the sensor with the smallest σ of its shift, its score)."""
        obs: dict[str, tuple[str, Score]] = {}
        for (mode, sensor), sc in scores.items():
            if mode in self.bridge.decision_modes and (
                mode not in obs or sc.sigma_percent < obs[mode][1].sigma_percent
            ):
                obs[mode] = (sensor, sc)
        return obs

    def _locate(self, result: WindowResult, obs: dict[str, tuple[str, Score]], penalty: float) -> None:
        """Which supports, how deep (into ``result``), or why not (``result.undecided``)."""
        observed = {
            m: Observation(
                sc.shift_percent,
                math.hypot(sc.sigma_percent, self.config.local_floor_percent if m != "M1" else 0.0),
            )
            for m, (_, sc) in obs.items()
        }

        def named(mode: str) -> str:
            return f"{mode}@{obs[mode][0]} {obs[mode][1].shift_percent:+.2f} %"

        pole = self._coincident(obs)
        if pole is not None:
            # Two local modes read at one frequency are one pole seen by two sensors (deep RHS scour
            # drops M5 onto M4, and S1's band takes it): it belongs to the mode that moved to get
            # there, and the other mode was not seen. Without this, a continuous depth lets a small
            # phantom scour at the other support explain the misread shift.
            same, keep = pole
            result.set_aside = f"{named(same)} (the same pole as {named(keep)})"
            observed.pop(same)
        if self.bridge.rise_is_misread:
            # Scour only lowers a frequency: a local mode risen beyond the alarm's own threshold is
            # another pole read for it, and its support is unseen, not shown unscoured (the
            # three-span's pier 2 read +0.95 %, z +6, while 1 m at pier 2 was put at the unseen
            # west abutment by elimination).
            z_star = self.threshold_z(obs["M1"][1].dof if "M1" in obs else 1, 1)
            for mode in [m for m in observed if m in self.bridge.support_of and obs[m][1].z > z_star]:
                result.set_aside = ", ".join(filter(None, (result.set_aside, f"{named(mode)} (risen)")))
                observed.pop(mode)
        inv = invert(self.shift_models, observed, self.config.model_error, penalty=penalty)
        result.fit_chi2, result.fit_dof = inv.chi2_fit, len(observed) - len(inv.supports)
        if inv.chi2_fit > self.consistency_limit(result.fit_dof):
            # Shifts that no scour state explains: a local mode misread (a wrong pole, or a
            # neighbour that scour moved into its band: M5 below M4 for deep RHS scour) or no
            # scour at all. The suspect is the local mode without which the rest fit best; if the
            # rest then fit a state that leaves the suspect's own support unscoured, the alarm
            # stands on them and the suspect is set aside (a support whose own mode contradicts
            # the rest is never named).
            suspect = self._suspect(observed, penalty)
            rest = {m: o for m, o in observed.items() if m != suspect}
            retry = None
            if suspect is not None:
                retry = invert(self.shift_models, rest, self.config.model_error, penalty=penalty)
            retry_dof = len(rest) - len(retry.supports) if retry else 0
            if (
                suspect is None
                or retry is None
                or retry.chi2_fit > self.consistency_limit(retry_dof)
                or self.bridge.support_of[suspect] in retry.supports
            ):
                result.undecided = (
                    f"alarm not raised: no scour state explains the shifts (fit χ² {inv.chi2_fit:.1f}"
                    f" > {self.consistency_limit(result.fit_dof):.1f} at {result.fit_dof} dof);"
                    f" suspect {named(suspect) if suspect else 'none'}: an identification problem, not scour"
                )
                self._alarm_run = 0
                return
            result.set_aside = named(suspect)
            inv, observed = retry, rest
            result.fit_chi2, result.fit_dof = retry.chi2_fit, retry_dof
        self._claim(result, inv, observed, obs)

    def _claim(
        self,
        result: WindowResult,
        inv: Inversion,
        observed: dict[str, Observation],
        obs: dict[str, tuple[str, Score]],
    ) -> None:
        """Name the inversion's supports, or say why the location is undetermined: a support whose
        local mode was not seen, or a runner-up too close to the best set."""
        m1 = self._m1_text(result)
        result.runner_up, result.log10_odds = list(inv.runner_up), inv.log10_odds
        local, titles = self.bridge.local_mode, self.bridge.titles
        blind = [s for s in self.bridge.supports if local[s] not in observed]
        if len(blind) > 1 and set(inv.supports) & set(blind):
            # A support whose own local mode was not seen is named only by elimination (every
            # other support seen): M1 alone cannot tell 3 m at an abutment from 1 m at the pier.
            unseen = ", ".join(
                f"{local[s]} {'set aside' if local[s] in obs else 'not identified'}" for s in blind
            )
            result.candidates = [[s] for s in blind]
            result.undetermined = (
                f"scour alarm ({m1}) but location undetermined: {unseen}, so"
                f" {' or '.join(titles[s] for s in blind)} cannot be told apart"
            )
            return
        if inv.log10_odds < self.config.location_log10_odds:
            # The data favour the best set, but not enough over a set that leaves one of its
            # supports unscoured: naming it would send an inspector to the wrong support too often
            # (early pier scour moves M1 long before M6, and a small abutment scour explains it
            # nearly as well).
            result.candidates = [inv.supports, list(inv.runner_up)]
            result.undetermined = (
                f"scour alarm ({m1}) but location undetermined between {set_title(inv.supports, titles)} and"
                f" {set_title(inv.runner_up, titles)}: odds {odds_text(inv.log10_odds)} to 1, fewer than"
                f" {odds_text(self.config.location_log10_odds)} to 1"
            )
            return
        result.supports = inv.supports
        result.depths_m = {s: inv.depths_m[s] for s in inv.supports}
        fit, spread = inv.sigma_fit_m, inv.sigma_convention_m
        result.depth_sigma_m = {
            s: math.hypot(self.config.depth_sigma_scale * fit[s], spread.get(s, 0.0)) for s in inv.supports
        }
        result.depth_sigma_parts_m = {s: (fit[s], spread.get(s, 0.0)) for s in inv.supports}
        result.confidence = inv.confidence
