"""Generalized eigen solution, shape-based mode labels M1…M6, and Rayleigh damping (Eq. 3–4).

Modes are labelled by where their kinetic energy sits, not by sort order: with RHS scour the
RHS-abutment mode M5 drops below the LHS-abutment mode M4, and sort order would swap them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse.linalg
from numpy.typing import NDArray

from bridge_model.fem.bridge import UX, BridgeModel, layout_of

CATEGORIES: tuple[str, ...] = (
    "deck_horizontal",
    "deck_vertical",
    "lhs_abutment",
    "pier",
    "rhs_abutment",
)
"""Where a mode's kinetic energy can be dominated on the paper's bridge: deck sway, deck bending,
or one support (any other bridge: the deck's two and each support's own name, ``categories``)."""

MODE_RULES: dict[str, tuple[str, int]] = {
    "M1": ("deck_horizontal", 0),
    "M2": ("deck_vertical", 0),
    "M3": ("deck_vertical", 1),
    "M4": ("lhs_abutment", 0),
    "M5": ("rhs_abutment", 0),
    "M6": ("pier", 0),
}
"""Paper label → (dominant category, rank among modes of that category, 0 = lowest)."""

DECK_CATEGORIES: tuple[str, ...] = ("deck_horizontal", "deck_vertical")


def categories(model: BridgeModel) -> tuple[str, ...]:
    """The energy categories of ``model``'s bridge: the deck's two, then its supports left to right."""
    layout = layout_of(model.config)
    return (*DECK_CATEGORIES, *(layout.category(n) for n in layout.names))


@dataclass(frozen=True)
class Modes:
    """Lowest eigenpairs of K φ = ω² M φ, mass-normalised (φᵀMφ = 1)."""

    frequencies_hz: NDArray[np.float64]
    shapes: NDArray[np.float64]
    """Active DOFs × modes."""
    energy_share: NDArray[np.float64]
    """Modes × categories: fraction of modal kinetic energy in each category (rows sum to 1)."""
    categories: tuple[str, ...] = CATEGORIES
    """The columns of ``energy_share`` (``categories(model)``)."""

    @property
    def omegas(self) -> NDArray[np.float64]:
        return 2.0 * math.pi * self.frequencies_hz

    def dominant(self, k: int) -> str:
        return self.categories[int(np.argmax(self.energy_share[k]))]


def solve_modes(model: BridgeModel, n_modes: int = 30) -> Modes:
    """Lowest ``n_modes`` undamped modes (dense LAPACK: the reduced model has < 700 DOFs)."""
    n_modes = min(n_modes, model.dof_active)
    K, M = model.K.toarray(), model.M.toarray()
    w2, phi = scipy.linalg.eigh(K, M, subset_by_index=[0, n_modes - 1], driver="gvx")
    if w2[0] <= 0:
        raise ValueError(f"the model is unstable or a mechanism: lowest eigenvalue {w2[0]:.3g}")
    share = energy_shares(model, phi)
    return Modes(np.sqrt(w2) / (2.0 * math.pi), phi, share, categories(model))


def lowest_modes(model: BridgeModel, n_modes: int = 12) -> Modes:
    """The lowest ``n_modes`` by sparse shift-invert Lanczos (≈ 20 ms, a fifth of the dense solve;
    equal to it within 1e-7): what repeated solves (inversion, model updating, sweeps) use."""
    # A fixed start vector: ARPACK's default is random, and the same model then gave frequencies
    # that differed in the 9th digit from run to run (an inversion's depth with them).
    start = np.ones(model.dof_active)
    w2, phi = scipy.sparse.linalg.eigsh(model.K.tocsc(), k=n_modes, M=model.M.tocsc(), sigma=0.0, v0=start)
    order = np.argsort(w2)
    w2, phi = w2[order], phi[:, order]
    if w2[0] <= 0:
        raise ValueError(f"the model is unstable or a mechanism: lowest eigenvalue {w2[0]:.3g}")
    return Modes(np.sqrt(w2) / (2.0 * math.pi), phi, energy_shares(model, phi), categories(model))


def labelled_frequencies(model: BridgeModel) -> dict[str, float]:
    """M1–M6 (Hz) by the energy rule from the lowest 12 modes, or 24 when scour or a bridge's
    factors push a labelled mode above the 12th."""
    for n in (12, 24, 48):
        modes = lowest_modes(model, min(n, model.dof_active - 1))
        try:
            return {m: float(modes.frequencies_hz[i]) for m, i in label_modes(modes).items()}
        except ValueError:
            if n == 48:
                raise
    raise AssertionError("unreachable")


def energy_shares(model: BridgeModel, phi: NDArray[np.float64]) -> NDArray[np.float64]:
    """Kinetic-energy fraction per category: e = φ ⊙ (Mφ) summed over each category's DOFs."""
    e = phi * (model.M @ phi)
    group, offset = model.dof_group, model.dof_offset
    masks = [(group == "deck") & (offset == UX), (group == "deck") & (offset != UX)]
    masks += [group == name for name in layout_of(model.config).names]
    share = np.stack([e[m].sum(axis=0) for m in masks], axis=1)
    return share / share.sum(axis=1, keepdims=True)


def label_modes(modes: Modes) -> dict[str, int]:
    """Paper label → index into ``modes`` by the dominant-energy rule of MODE_RULES."""
    dominant = [modes.dominant(k) for k in range(len(modes.frequencies_hz))]
    labels: dict[str, int] = {}
    for label, (category, rank) in MODE_RULES.items():
        hits = [k for k, d in enumerate(dominant) if d == category]
        if len(hits) <= rank:
            raise ValueError(
                f"{label}: fewer than {rank + 1} {category} modes among the lowest "
                f"{len(dominant)}; solve for more modes"
            )
        labels[label] = hits[rank]
    return labels


def rayleigh_coefficients(omega1: float, omega2: float, zeta: float) -> tuple[float, float]:
    """α (1/s) and β (s) of C = αM + βK giving ζ at ω1 and ω2 (Eq. 3)."""
    alpha = 2.0 * zeta * omega1 * omega2 / (omega1 + omega2)
    beta = 2.0 * zeta / (omega1 + omega2)
    return alpha, beta


def rayleigh_damping_ratio(
    omega: NDArray[np.float64] | float, alpha: float, beta: float
) -> NDArray[np.float64]:
    """ζ(ω) = α/(2ω) + βω/2 for Rayleigh damping."""
    w = np.asarray(omega, dtype=float)
    return alpha / (2.0 * w) + beta * w / 2.0


@dataclass(frozen=True)
class ModalSummary:
    """The six paper modes of one scour state, ready for tables, JSON and plots."""

    dof_total: int
    dof_active: int
    frequencies_hz: dict[str, float]
    dominant: dict[str, str]
    index: dict[str, int]
    rayleigh_alpha: float
    rayleigh_beta: float


def summarise(model: BridgeModel, modes: Modes | None = None) -> ModalSummary:
    modes = modes or solve_modes(model)
    labels = label_modes(modes)
    alpha, beta = rayleigh_coefficients(modes.omegas[0], modes.omegas[1], model.config.damping_ratio)
    return ModalSummary(
        dof_total=model.dof_total,
        dof_active=model.dof_active,
        frequencies_hz={m: float(modes.frequencies_hz[k]) for m, k in labels.items()},
        dominant={m: modes.dominant(k) for m, k in labels.items()},
        index=labels,
        rayleigh_alpha=alpha,
        rayleigh_beta=beta,
    )
