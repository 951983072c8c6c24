"""Model updating: the owner's design model fitted to the bridge the baseline measured.

The design model is not the bridge (SPEC §9): soil stiffness is uncertain by tens of percent,
concrete E by ±10 %, masses by a few percent. After its healthy baseline the locator fits four
factors (:class:`bridge_model.config.Factors`: soil, deck E, substructure E, mass) to the measured
mean frequencies of M1–M6, weighted by each mean's σ, in log space, with a Gaussian prior on each
factor (its design uncertainty) and hard bounds. Frequencies alone cannot tell all stiffnesses × c
from all masses × c; the prior (mass known best) settles that direction.

M2 and M3 (deck bending) are what pin the deck's E: M1 and M4–M6 barely feel it. The inversion
then uses the updated model, once per soil-profile convention (healthy data cannot choose one).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from bridge_model.config import BridgeConfig, Factors
from bridge_model.fem.bridge import assemble
from bridge_model.fem.support_modes import named_frequencies

FITTED: tuple[str, ...] = ("soil_stiffness_factor", "deck_E_factor", "substructure_E_factor", "mass_factor")
PRIOR_SIGMA: dict[str, float] = {
    "soil_stiffness_factor": 0.3,
    "deck_E_factor": 0.1,
    "substructure_E_factor": 0.1,
    "mass_factor": 0.03,
}
"""Relative prior σ of each factor (SPEC §9: soil tens of %, concrete E ±10 %, masses a few %)."""
BOUNDS: dict[str, tuple[float, float]] = {
    "soil_stiffness_factor": (0.5, 2.0),
    "deck_E_factor": (0.7, 1.3),
    "substructure_E_factor": (0.7, 1.3),
    "mass_factor": (0.85, 1.15),
}
MODEL_ERROR = 0.001
"""Relative σ added to every measured mean: what the FE model cannot match of an identified
frequency (the integrator's period elongation, mesh), so that a mean known to 1e-5 does not
pretend the model is that exact."""


def model_frequencies(config: BridgeConfig) -> dict[str, float]:
    """The named modes of a healthy bridge (M1–M6 on the paper's, labelled by kinetic-energy
    share; M1 and the local modes on any other), Hz."""
    return named_frequencies(assemble(config), with_deck=True)


@dataclass(frozen=True)
class ModelUpdate:
    """The fitted bridge: its factors, their 1σ, and the fit per mode."""

    factors: dict[str, float]
    sigma: dict[str, float] = field(default_factory=dict)
    """1σ of each factor (relative, from the fit's covariance)."""
    measured_hz: dict[str, float] = field(default_factory=dict)
    model_hz: dict[str, float] = field(default_factory=dict)
    """The updated model's healthy frequencies."""
    residual_percent: dict[str, float] = field(default_factory=dict)
    """(measured − updated model) / measured, % per mode."""
    design_hz: dict[str, float] = field(default_factory=dict)
    iterations: int = 0

    def bridge(self, design: BridgeConfig | None = None, soil_profile: str = "original") -> BridgeConfig:
        factors = Factors(**self.factors, soil_profile=soil_profile)  # type: ignore[arg-type]
        return (design or BridgeConfig()).with_factors(factors)

    def to_json(self) -> dict[str, object]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, object]) -> ModelUpdate:
        return cls(**data)  # type: ignore[arg-type]

    def summary(self) -> str:
        parts = [
            f"{k.replace('_factor', '')} ×{v:.3f}±{self.sigma.get(k, math.nan):.3f}"
            for k, v in self.factors.items()
        ]
        worst = max((abs(v) for v in self.residual_percent.values()), default=math.nan)
        return ", ".join(parts) + f"; worst mode residual {worst:.2f} %"


def fit_factors(
    measured: dict[str, tuple[float, float]],
    design: BridgeConfig | None = None,
    iterations: int = 8,
) -> ModelUpdate:
    """Bounded, σ-weighted Gauss–Newton fit of :data:`FITTED` to measured healthy frequencies.

    ``measured``: mode → (mean frequency Hz, its σ Hz; NaN σ: 1 % assumed). Modes the model does not
    label are ignored; at least two are needed.
    """
    design = design or BridgeConfig()
    names = list(FITTED)
    named = model_frequencies(design)
    modes = [m for m, (f, _) in measured.items() if math.isfinite(f) and f > 0 and m in named]
    if len(modes) < 2:
        raise ValueError(f"model updating needs at least two measured modes, got {modes}")
    f_meas = np.array([measured[m][0] for m in modes])
    rel = np.array(
        [
            math.hypot(s / f if math.isfinite(s) and s > 0 else 0.01, MODEL_ERROR)
            for m, (f, s) in ((m, measured[m]) for m in modes)
        ]
    )
    prior = np.array([PRIOR_SIGMA[n] for n in names])
    lo = np.log([BOUNDS[n][0] for n in names])
    hi = np.log([BOUNDS[n][1] for n in names])

    def freqs(x: np.ndarray) -> np.ndarray:
        factors = Factors(**{n: float(math.exp(v)) for n, v in zip(names, x, strict=True)})  # type: ignore[arg-type]
        f = model_frequencies(design.with_factors(factors))
        return np.array([f[m] for m in modes])

    x = np.zeros(len(names))
    f_x = freqs(x)
    design_hz = dict(zip(modes, map(float, f_x), strict=True))
    h = 1e-3
    n_iter = 0
    cov = np.full((len(names), len(names)), math.nan)
    for n_iter in range(1, iterations + 1):  # noqa: B007 - reported
        J = np.empty((len(modes), len(names)))
        for k in range(len(names)):
            xk = x.copy()
            xk[k] += h
            J[:, k] = (np.log(freqs(xk)) - np.log(f_x)) / h
        r = (np.log(f_meas) - np.log(f_x)) / rel
        Jw = J / rel[:, None]
        A = Jw.T @ Jw + np.diag(1.0 / prior**2)
        g = Jw.T @ r - x / prior**2
        cov = np.linalg.inv(A)
        step = cov @ g
        x_new = np.clip(x + step, lo, hi)
        f_new = freqs(x_new)
        moved = float(np.max(np.abs(x_new - x)))
        x, f_x = x_new, f_new
        if moved < 1e-5:
            break
    factors = {n: float(math.exp(v)) for n, v in zip(names, x, strict=True)}
    return ModelUpdate(
        factors=factors,
        sigma={n: float(factors[n] * math.sqrt(max(cov[k, k], 0.0))) for k, n in enumerate(names)},
        measured_hz=dict(zip(modes, map(float, f_meas), strict=True)),
        model_hz=dict(zip(modes, map(float, f_x), strict=True)),
        residual_percent={
            m: float(100.0 * (fm - fx) / fm) for m, fm, fx in zip(modes, f_meas, f_x, strict=True)
        },
        design_hz=design_hz,
        iterations=n_iter,
    )
