"""Where and how deep: invert observed frequency shifts through the FE model's shift-versus-depth map.

Scour in the model removes whole spring pairs (0.5 m each) from the top of a support's piles, so a
scour state is a point on a grid of depths per support. For each candidate state the FE model gives
the relative shift of every tracked mode; the state whose predicted shifts best match the observed
ones (χ² with each observation's σ) is the location, and a Gauss–Newton step from it, with its
covariance, gives a continuous depth and its uncertainty. Candidates come from each support's own
1-D curves (its local mode and M1), so a pass costs tens of cached eigen-solves, not the whole grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from itertools import product

import numpy as np

from bridge_model.config import BridgeConfig, ScourState
from bridge_model.fem.bridge import assemble
from bridge_model.fem.modes import label_modes, lowest_modes
from bridge_model.names import SUPPORTS

LOCAL_MODE = {"lhs": "M4", "rhs": "M5", "pier": "M6"}
"""The local mode that reveals each support (paper §4.3)."""


@dataclass(frozen=True)
class Observation:
    shift_percent: float
    sigma_percent: float


@dataclass(frozen=True)
class Inversion:
    depths_m: dict[str, float]
    """Per support: continuous depth estimate (0 where not scoured)."""
    sigma_m: dict[str, float]
    grid_depths_m: dict[str, float]
    """The best grid state (whole spring pairs)."""
    chi2: float
    """χ² of the best grid state plus the support penalty (what the candidates are ranked by)."""
    chi2_fit: float
    """χ² of the refined (continuous-depth) state alone: the goodness of fit."""
    residual_z: dict[str, float]
    """Per mode: (observed − predicted) / σ at the refined state."""
    confidence: float
    """Posterior probability of the chosen set of supports against the best other set (equal priors)."""

    @property
    def supports(self) -> list[str]:
        return [s for s in SUPPORTS if self.grid_depths_m[s] > 0]


class ShiftModel:
    """Predicted % shifts of M1–M6 for a scour state, from the FE eigen analysis (cached)."""

    def __init__(self, config: BridgeConfig | None = None, max_depth_m: float = 6.0) -> None:
        self.config = config or BridgeConfig()
        self.step_m = self.config.mesh.element_m
        self.max_depth_m = min(max_depth_m, self.config.geometry.pile_length_m - self.step_m)
        self.grid = np.round(np.arange(0.0, self.max_depth_m + 1e-9, self.step_m), 6)
        self._healthy = self._frequencies((0.0, 0.0, 0.0))

    @lru_cache(maxsize=4096)  # noqa: B019 - one model per process, lives as long as it
    def _frequencies(self, depths: tuple[float, float, float]) -> dict[str, float]:
        """M1–M6 of one scour state (lowest 12 modes, labelled by kinetic-energy share)."""
        modes = lowest_modes(assemble(self.config, ScourState(*depths)))
        return {name: float(modes.frequencies_hz[i]) for name, i in label_modes(modes).items()}

    def shifts(self, depths: tuple[float, float, float]) -> dict[str, float]:
        f = self._frequencies(tuple(round(float(d), 6) for d in depths))  # type: ignore[arg-type]
        return {m: 100.0 * (f[m] / self._healthy[m] - 1.0) for m in self._healthy}

    def curve(self, support: str, mode: str) -> tuple[np.ndarray, np.ndarray]:
        """Shift of ``mode`` (%) against depth at ``support`` alone, on the grid."""
        i = SUPPORTS.index(support)
        out = []
        for d in self.grid:
            depths = [0.0, 0.0, 0.0]
            depths[i] = float(d)
            out.append(self.shifts(tuple(depths)))  # type: ignore[arg-type]
        return self.grid, np.array([o[mode] for o in out])

    def depth_from(self, support: str, mode: str, shift_percent: float) -> float:
        """Depth (m) at which ``mode`` alone would have shifted by ``shift_percent`` (monotone curve)."""
        d, s = self.curve(support, mode)
        order = np.argsort(s)  # np.interp needs increasing abscissae; shifts fall as depth grows
        return float(np.interp(shift_percent, s[order], d[order]))


def _chi2(
    model: ShiftModel, depths: tuple[float, float, float], obs: dict[str, Observation], model_error: float
) -> float:
    pred = model.shifts(depths)
    total = 0.0
    for mode, o in obs.items():
        sigma2 = o.sigma_percent**2 + (model_error * pred[mode]) ** 2
        total += (o.shift_percent - pred[mode]) ** 2 / sigma2
    return total


def invert(
    model: ShiftModel, obs: dict[str, Observation], model_error: float = 0.03, penalty: float = 0.0
) -> Inversion:
    """Best scoured state for the observed shifts (at least one support scoured).

    ``obs``: mode → observed shift and its σ (both %). ``model_error``: relative error allowed on
    each predicted shift (FE versus identified, e.g. the integrator's period elongation).
    ``penalty``: χ² charged per scoured support, so that a support is only added when the data ask
    for it as strongly as the alarm asks for any scour (the locator passes its threshold z*²);
    without it one weakly excited, merged local mode adds a phantom support.
    """
    if not obs:
        raise ValueError("no observations to invert")
    grid = model.grid
    candidates: dict[str, set[float]] = {s: {0.0} for s in SUPPORTS}
    for s in SUPPORTS:
        for mode in (LOCAL_MODE[s], "M1"):
            if mode in obs:
                d = model.depth_from(s, mode, obs[mode].shift_percent)
                k = int(np.searchsorted(grid, d))
                for j in (k - 1, k, k + 1):
                    if 0 <= j < grid.size:
                        candidates[s].add(float(grid[j]))
    scored = []
    for lhs, pier, rhs in product(*(sorted(candidates[s]) for s in SUPPORTS)):
        combo = (lhs, pier, rhs)
        if any(combo):
            n_scoured = sum(d > 0 for d in combo)
            scored.append((_chi2(model, combo, obs, model_error) + penalty * n_scoured, combo))
    scored.sort()
    chi2, best = scored[0]
    best_set = tuple(d > 0 for d in best)
    other = next((c for c, combo in scored if tuple(d > 0 for d in combo) != best_set), math.inf)
    confidence = 1.0 / (1.0 + math.exp(-min(0.5 * (other - chi2), 700.0)))
    depths, sigma, residual_z = _refine(model, best, obs, model_error)
    return Inversion(
        depths_m=dict(zip(SUPPORTS, depths, strict=True)),
        sigma_m=dict(zip(SUPPORTS, sigma, strict=True)),
        grid_depths_m=dict(zip(SUPPORTS, best, strict=True)),
        chi2=chi2,
        chi2_fit=float(sum(z * z for z in residual_z.values())),
        residual_z=residual_z,
        confidence=confidence,
    )


def _refine(
    model: ShiftModel, best: tuple[float, ...], obs: dict[str, Observation], model_error: float
) -> tuple[list[float], list[float], dict[str, float]]:
    """One weighted Gauss–Newton step from the grid state over its scoured supports (finite
    differences one spring pair deep), step clipped to ±½ pair; σ from (JᵀWJ)⁻¹; the residuals
    (observed − predicted, in σ) after the step, linearised."""
    scoured = [i for i, d in enumerate(best) if d > 0]
    modes = list(obs)
    pred0 = model.shifts(best)  # type: ignore[arg-type]
    r = np.array([obs[m].shift_percent - pred0[m] for m in modes])
    w = np.array([1.0 / (obs[m].sigma_percent ** 2 + (model_error * pred0[m]) ** 2) for m in modes])
    h = model.step_m
    J = np.zeros((len(modes), len(scoured)))
    for c, i in enumerate(scoured):
        up = list(best)
        up[i] = best[i] + h if best[i] + h <= model.max_depth_m else best[i] - h
        p = model.shifts(tuple(up))  # type: ignore[arg-type]
        J[:, c] = [(p[m] - pred0[m]) / (up[i] - best[i]) for m in modes]
    depths = list(best)
    sigma = [0.0, 0.0, 0.0]
    A = J.T @ (w[:, None] * J)
    try:
        cov = np.linalg.inv(A)
    except np.linalg.LinAlgError:
        z = r * np.sqrt(w)
        return (
            depths,
            [math.nan if i in scoured else 0.0 for i in range(3)],
            dict(zip(modes, map(float, z), strict=True)),
        )
    step = np.clip(cov @ (J.T @ (w * r)), -h / 2, h / 2)
    for c, i in enumerate(scoured):
        depths[i] = float(best[i] + step[c])
        sigma[i] = float(math.sqrt(max(cov[c, c], 0.0)))
    z = (r - J @ step) * np.sqrt(w)
    return depths, sigma, dict(zip(modes, map(float, z), strict=True))
