"""Where and how deep: invert observed frequency shifts through the FE model's shift-versus-depth map.

Candidate scour states sit on a grid of depths per support (one spring spacing, 0.5 m). For each
the FE model gives the relative shift of every tracked mode; the state whose predicted shifts best
match the observed ones (χ² with each observation's σ) is the location, and Gauss–Newton iterations
from it over continuous depths (the model scours any depth), with their covariance, give the depth
and its uncertainty. Candidates come from each support's own
1-D curves (its local mode and M1), so a pass costs tens of cached eigen-solves, not the whole grid.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from itertools import product

import numpy as np

from bridge_model.config import BridgeConfig, ScourState
from bridge_model.fem.bridge import assemble, layout_of
from bridge_model.fem.support_modes import named_frequencies
from locator_node.bridge_plan import local_mode_names


@dataclass(frozen=True)
class Observation:
    shift_percent: float
    sigma_percent: float


@dataclass(frozen=True)
class Inversion:
    depths_m: dict[str, float]
    """Per support: continuous depth estimate (0 where not scoured)."""
    sigma_m: dict[str, float]
    """Per support: the depth's σ — the fit's (``sigma_fit_m``) and the soil conventions' spread
    (``sigma_convention_m``) together."""
    grid_depths_m: dict[str, float]
    """Where the refinement of the chosen supports started (0 where not scoured)."""
    chi2: float
    """Fit χ² plus the support penalty: what the candidate sets are ranked by."""
    chi2_fit: float
    """χ² of the refined (continuous-depth) state alone: the goodness of fit."""
    residual_z: dict[str, float]
    """Per mode: (observed − predicted) / σ at the refined state."""
    confidence: float
    """Posterior probability of the chosen set of supports against the best other set (equal priors)."""
    sigma_convention_m: dict[str, float] = field(default_factory=dict)
    """Per support: the spread of the depth between the soil conventions (0 with one model)."""
    set_scores: dict[tuple[str, ...], float] = field(default_factory=dict)
    """Every non-empty support set's best score (refined fit χ² + penalty), over the models."""

    @property
    def supports(self) -> list[str]:
        return [s for s, d in self.grid_depths_m.items() if d > 0]

    @property
    def sigma_fit_m(self) -> dict[str, float]:
        """Per support: the fit's own σ (Gauss–Newton covariance, likelihood-weighted over the
        conventions), without their spread."""
        return {
            s: math.sqrt(max(v**2 - self.sigma_convention_m.get(s, 0.0) ** 2, 0.0))
            for s, v in self.sigma_m.items()
        }

    @property
    def runner_up(self) -> tuple[str, ...]:
        """The claim's rival: the best-scoring set that leaves one of the named supports unscoured
        (a superset names no wrong support, so it is no rival); () when there is none."""
        named = set(self.supports)
        rivals = {t: v for t, v in self.set_scores.items() if not named <= set(t)}
        return min(rivals, key=lambda t: rivals[t]) if rivals else ()

    @property
    def log10_odds(self) -> float:
        """log10 of the likelihood ratio of the named set against its rival (the penalty counting
        as a prior): how many times better the data fit the claim than the best alternative in
        which a named support is not scoured. inf without a rival."""
        rival = self.runner_up
        if not rival:
            return math.inf
        return (self.set_scores[rival] - self.chi2) / (2.0 * math.log(10.0))


class ShiftModel:
    """Predicted % shifts of the named modes (M1–M6 on the paper's bridge; M1 and each support's
    local mode on any other) for a scour state, from the FE eigen analysis (cached). A state is a
    tuple of depths, one per support left to right (``supports``)."""

    def __init__(self, config: BridgeConfig | None = None, max_depth_m: float = 6.0) -> None:
        self.config = config or BridgeConfig()
        layout = layout_of(self.config)
        self.supports: tuple[str, ...] = layout.names
        self.local_mode = local_mode_names(self.config)
        """Support → its local mode's name."""
        self.step_m = self.config.mesh.element_m
        shortest = min(s.pile_length_m for s in layout.supports)
        self.max_depth_m = min(max_depth_m, shortest - self.step_m)
        self.grid = np.round(np.arange(0.0, self.max_depth_m + 1e-9, self.step_m), 6)
        self._healthy = self._frequencies((0.0,) * len(self.supports))

    @lru_cache(maxsize=4096)  # noqa: B019 - one model per process, lives as long as it
    def _frequencies(self, depths: tuple[float, ...]) -> dict[str, float]:
        """The named modes of one scour state (``named_frequencies``)."""
        if layout_of(self.config).is_paper:  # the paper's state type, as it always was
            return named_frequencies(assemble(self.config, ScourState(*depths)))
        return named_frequencies(assemble(self.config, dict(zip(self.supports, depths, strict=True))))

    def shifts(self, depths: tuple[float, ...]) -> dict[str, float]:
        f = self._frequencies(tuple(round(float(d), 3) for d in depths))
        return {m: 100.0 * (f[m] / self._healthy[m] - 1.0) for m in self._healthy}

    def curve(self, support: str, mode: str) -> tuple[np.ndarray, np.ndarray]:
        """Shift of ``mode`` (%) against depth at ``support`` alone, on the grid."""
        i = self.supports.index(support)
        out = []
        for d in self.grid:
            depths = [0.0] * len(self.supports)
            depths[i] = float(d)
            out.append(self.shifts(tuple(depths)))
        return self.grid, np.array([o[mode] for o in out])

    def depth_from(self, support: str, mode: str, shift_percent: float) -> float:
        """Depth (m) at which ``mode`` alone would have shifted by ``shift_percent`` (monotone curve)."""
        d, s = self.curve(support, mode)
        order = np.argsort(s)  # np.interp needs increasing abscissae; shifts fall as depth grows
        return float(np.interp(shift_percent, s[order], d[order]))


def invert(
    models: ShiftModel | Sequence[ShiftModel],
    obs: dict[str, Observation],
    model_error: float = 0.03,
    penalty: float = 0.0,
) -> Inversion:
    """Best scoured state for the observed shifts (at least one support scoured).

    ``models``: one shift model, or several candidate models of the same bridge (the soil-profile
    conventions); the best fitting one names the supports, and the depths are averaged over the
    candidates that agree on them, weighted by their likelihood, their spread entering σ (so the
    depth's uncertainty carries the convention that healthy data cannot choose).
    ``obs``: mode → observed shift and its σ (both %). ``model_error``: relative error allowed on
    each predicted shift (FE versus identified, e.g. the integrator's period elongation).
    ``penalty``: χ² charged per scoured support, so that a support is added only when the data ask
    for it (the locator passes the χ²(1) quantile at its false-alarm rate).
    """
    if not obs:
        raise ValueError("no observations to invert")
    candidates = [models] if isinstance(models, ShiftModel) else list(models)
    results = [_invert_one(m, obs, model_error, penalty) for m in candidates]
    best = min(results, key=lambda r: r.chi2)
    scores: dict[tuple[str, ...], float] = {}
    for r in results:  # each set at its best over the models: the rival is judged as kindly
        for t, v in r.set_scores.items():
            scores[t] = min(v, scores.get(t, math.inf))
    best = replace(best, set_scores=scores)
    agree = [r for r in results if r.supports == best.supports]
    if len(agree) < 2:
        return best
    fit = np.array([r.chi2_fit for r in agree])
    w = np.exp(-0.5 * (fit - fit.min()))
    w /= w.sum()
    depths, sigma, spread = dict(best.depths_m), dict(best.sigma_m), {}
    for s in best.supports:
        d = np.array([r.depths_m[s] for r in agree])
        sg = np.array([r.sigma_m[s] for r in agree])
        mean = float(w @ d)
        depths[s] = mean
        spread[s] = float(math.sqrt(w @ (d - mean) ** 2))
        sigma[s] = float(math.sqrt(w @ sg**2 + spread[s] ** 2))
    return replace(best, depths_m=depths, sigma_m=sigma, sigma_convention_m=spread)


MIN_START_M = 0.25


def _start(model: ShiftModel, support: str, obs: dict[str, Observation]) -> float:
    """A support's starting depth: where its local mode's (else M1's) shift alone would put it."""
    for mode in (model.local_mode[support], "M1"):
        if mode in obs:
            return max(MIN_START_M, model.depth_from(support, mode, obs[mode].shift_percent))
    return 1.0


def _invert_one(
    model: ShiftModel, obs: dict[str, Observation], model_error: float, penalty: float
) -> Inversion:
    """Every non-empty set of supports starts where each member's own curve puts it and is refined
    over continuous depths; sets are ranked by fit χ² + penalty. Every set is refined, not only the
    best few by starting χ²: the claim is weighed against its best rival (``Inversion.log10_odds``),
    and an unrefined rival's starting χ² (far from its continuous optimum) would flatter the claim."""
    supports = model.supports
    start = {s: _start(model, s, obs) for s in supports}
    sets = [c for c in product((False, True), repeat=len(supports)) if any(c)]
    refined = []
    for chosen in sets:
        combo = tuple(start[s] if on else 0.0 for s, on in zip(supports, chosen, strict=True))
        depths, sigma, residual_z = _refine(model, combo, obs, model_error)
        fit = float(sum(z * z for z in residual_z.values()))
        refined.append((fit + penalty * sum(chosen), fit, combo, depths, sigma, residual_z))
    refined.sort(key=lambda r: r[0])
    score, fit, combo, depths, sigma, residual_z = refined[0]
    other = min((r[0] for r in refined[1:]), default=math.inf)
    confidence = 1.0 / (1.0 + math.exp(-min(0.5 * (other - score), 700.0)))
    set_scores = {tuple(s for s, d in zip(supports, r[2], strict=True) if d > 0): r[0] for r in refined}
    return Inversion(
        depths_m=dict(zip(supports, depths, strict=True)),
        sigma_m=dict(zip(supports, sigma, strict=True)),
        grid_depths_m=dict(zip(supports, combo, strict=True)),
        chi2=score,
        chi2_fit=fit,
        residual_z=residual_z,
        confidence=confidence,
        set_scores=set_scores,
    )


REFINE_ITERATIONS = 4
FD_STEP_M = 0.1
"""Finite-difference step of the refinement's Jacobian, m (scour depth is continuous)."""
MIN_DEPTH_M = 0.05


def _refine(
    model: ShiftModel, best: tuple[float, ...], obs: dict[str, Observation], model_error: float
) -> tuple[list[float], list[float], dict[str, float]]:
    """Weighted Gauss–Newton from the grid state over its scoured supports, continuous in depth
    (each step at most 1 m, depths kept within [5 cm, the model's deepest]; no clipping to the
    grid cell); σ from (JᵀWJ)⁻¹ at the solution; the residuals (observed − predicted, in σ) there."""
    scoured = [i for i, d in enumerate(best) if d > 0]
    modes = list(obs)
    depths = [float(d) for d in best]
    sigma = [0.0] * len(best)

    def residuals(at: list[float]) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
        pred = model.shifts(tuple(at))
        r = np.array([obs[m].shift_percent - pred[m] for m in modes])
        w = np.array([1.0 / (obs[m].sigma_percent ** 2 + (model_error * pred[m]) ** 2) for m in modes])
        return r, w, pred

    r, w, pred0 = residuals(depths)
    cov = None
    for _ in range(REFINE_ITERATIONS):
        J = np.zeros((len(modes), len(scoured)))
        for c, i in enumerate(scoured):
            up = list(depths)
            h = FD_STEP_M if depths[i] + FD_STEP_M <= model.max_depth_m else -FD_STEP_M
            up[i] = depths[i] + h
            p = model.shifts(tuple(up))
            J[:, c] = [(p[m] - pred0[m]) / h for m in modes]
        A = J.T @ (w[:, None] * J)
        try:
            cov = np.linalg.inv(A)
        except np.linalg.LinAlgError:
            cov = None
            break
        step = np.clip(cov @ (J.T @ (w * r)), -1.0, 1.0)
        trial = list(depths)
        for c, i in enumerate(scoured):
            trial[i] = float(np.clip(depths[i] + step[c], MIN_DEPTH_M, model.max_depth_m))
        r_t, w_t, pred_t = residuals(trial)
        if float(np.sum(w_t * r_t**2)) > float(np.sum(w * r**2)) + 1e-9:
            break  # no better: keep the current state
        moved = max(abs(a - b) for a, b in zip(trial, depths, strict=True))
        depths, r, w, pred0 = trial, r_t, w_t, pred_t
        if moved < 1e-3:
            break
    if cov is None:
        return (
            depths,
            [math.nan if i in scoured else 0.0 for i in range(len(best))],
            dict(zip(modes, map(float, r * np.sqrt(w)), strict=True)),
        )
    for c, i in enumerate(scoured):
        sigma[i] = float(math.sqrt(max(cov[c, c], 0.0)))
    z = r * np.sqrt(w)
    return depths, sigma, dict(zip(modes, map(float, z), strict=True))
