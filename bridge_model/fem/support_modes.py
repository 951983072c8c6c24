"""Each support's local mode, on any bridge, and how fast scour moves it (the paper's Fig. 5 in numbers).

A support's local mode is the lowest mode whose largest share of kinetic energy is in that
support's column and piles (SPEC §10): only its own scour moves it much, which is what lets the
locator say *where*. On the paper's bridge these are M4 (lhs), M5 (rhs) and M6 (pier); any bridge
is named by M1 (the lowest deck-sway mode) and its supports' local modes.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from bridge_model.config import BridgeConfig, Depths, ScourState, depth_of, pile_lengths
from bridge_model.fem.bridge import BridgeModel, assemble, layout_of
from bridge_model.fem.modes import (
    DECK_CATEGORIES,
    Modes,
    label_modes,
    labelled_frequencies,
    lowest_modes,
    solve_modes,
)

N_REPORTED = 12
"""How many of the lowest eigenfrequencies a report lists."""


def local_modes(modes: Modes, config: BridgeConfig) -> dict[str, int]:
    """Support name → index in ``modes`` of its local mode; ValueError naming a support whose
    local mode is not among them."""
    layout = layout_of(config)
    dominant = [modes.dominant(k) for k in range(len(modes.frequencies_hz))]
    out = {}
    for name in layout.names:
        hits = [k for k, d in enumerate(dominant) if d == layout.category(name)]
        if not hits:
            raise ValueError(f"{name}: no local mode among the lowest {len(dominant)}; solve for more modes")
        out[name] = hits[0]
    return out


def named_modes(modes: Modes, config: BridgeConfig) -> dict[str, int]:
    """Mode name → index: M1…M6 on the paper's bridge; M1 and each support's local mode (named
    by the support) on any other."""
    if layout_of(config).is_paper:
        return label_modes(modes)
    sway = [k for k in range(len(modes.frequencies_hz)) if modes.dominant(k) == "deck_horizontal"]
    if not sway:
        raise ValueError("M1: no deck-sway mode among the lowest modes; solve for more modes")
    return {"M1": sway[0], **local_modes(modes, config)}


def deck_modes(modes: Modes) -> dict[str, int]:
    """D1, D2, …: the deck's own modes other than M1 (most kinetic energy in the deck), in
    frequency order. Traffic excites them far more than any column's local mode, so a local mode's
    band must leave out those near it (the paper's M2 and M3 beside M4 and M5)."""
    decks = [k for k in range(len(modes.frequencies_hz)) if modes.dominant(k) in DECK_CATEGORIES]
    sway = next((k for k in decks if modes.dominant(k) == "deck_horizontal"), None)
    return {f"D{i + 1}": k for i, k in enumerate(k for k in decks if k != sway)}


def named_frequencies(model: BridgeModel, with_deck: bool = False) -> dict[str, float]:
    """The named modes of one assembled state, Hz: M1–M6 on the paper's bridge
    (``labelled_frequencies``, the same numbers), M1 and each support's local mode on any other
    (``with_deck``: and its deck modes D1, D2, … among those solved), from the lowest 12 modes by
    sparse Lanczos, or 24, 48 when a named one lies above them: what the locator's repeated solves
    (shift maps, model updating) use."""
    config = model.config
    if layout_of(config).is_paper:
        return labelled_frequencies(model)
    for n in (12, 24, 48):
        modes = lowest_modes(model, min(n, model.dof_active - 1))
        try:
            named = named_modes(modes, config)
            if with_deck:
                named = {**named, **deck_modes(modes)}
            return {m: float(modes.frequencies_hz[k]) for m, k in named.items()}
        except ValueError:
            if n == 48:
                raise
    raise AssertionError("unreachable")


def solve_named(config: BridgeConfig, scour: Depths) -> tuple[Modes, dict[str, int], dict[str, int]]:
    """The lowest modes (dense: 30, more when a named or local mode lies above them), the named
    modes and the local modes of one scour state."""
    return _named_of(assemble(config, scour))


def _named_of(model: BridgeModel) -> tuple[Modes, dict[str, int], dict[str, int]]:
    """``solve_named`` of an assembled model."""
    config = model.config
    for n in (30, 60, 120):
        modes = solve_modes(model, n)
        try:
            return modes, named_modes(modes, config), local_modes(modes, config)
        except ValueError:
            if n == 120:
                raise
    raise AssertionError("unreachable")


@dataclass(frozen=True)
class SupportModes:
    """The modal picture of one scour state of one bridge (``scourwatch modes --json``)."""

    dof_total: int
    dof_active: int
    """The model's DOF counts (``BridgeModel``)."""
    frequencies_hz: list[float]
    """The ``N_REPORTED`` lowest eigenfrequencies, ascending, Hz."""
    modes: dict[str, float]
    """Named modes, Hz (``named_modes``)."""
    dominant: dict[str, str]
    """Named mode → where most of its kinetic energy is (``Modes.dominant``)."""
    local: dict[str, float]
    """Support → its local mode's frequency, Hz."""
    local_names: dict[str, str]
    """Support → the name of its local mode among ``modes`` (M4, M6, M5 on the paper's bridge)."""
    sensitivity_percent_per_m: dict[str, dict[str, float]]
    """Support → named mode → % change of frequency per metre of that support's scour."""


def support_modes(config: BridgeConfig, scour: Depths | None = None) -> SupportModes:
    """Frequencies, named and local modes at ``scour``, and each named mode's sensitivity to each
    support's scour: a forward difference over one spring spacing Δz (the next pair removed)."""
    scour = ScourState() if scour is None else scour
    model = assemble(config, scour)
    modes, named, local = _named_of(model)
    f = {m: float(modes.frequencies_hz[k]) for m, k in named.items()}
    sensitivity: dict[str, dict[str, float]] = {}
    for support in layout_of(config).names:
        other, step = _stepped(config, scour, support)
        modes2 = solve_modes(assemble(config, other), len(modes.frequencies_hz))
        f2 = {m: float(modes2.frequencies_hz[k]) for m, k in tracked(modes, named, modes2, model.M).items()}
        sensitivity[support] = {m: 100.0 * (f2[m] - f[m]) / f[m] / step for m in f}
    return SupportModes(
        dof_total=model.dof_total,
        dof_active=model.dof_active,
        frequencies_hz=[float(v) for v in modes.frequencies_hz[:N_REPORTED]],
        modes=f,
        dominant={m: modes.dominant(k) for m, k in named.items()},
        local={s: float(modes.frequencies_hz[k]) for s, k in local.items()},
        local_names={s: next(m for m, i in named.items() if i == k) for s, k in local.items()},
        sensitivity_percent_per_m=sensitivity,
    )


def tracked(base: Modes, named: Mapping[str, int], other: Modes, mass: Any) -> dict[str, int]:
    """Each named mode of ``base`` in ``other``: the mode whose shape is most like it (the
    mass-weighted modal assurance criterion; shapes are mass-normalised). Near-equal local modes
    (identical piers) swap their energy labels between neighbouring states; their shapes do not
    jump, so a sensitivity follows one physical mode."""
    shapes = base.shapes[:, list(named.values())]
    mac = (shapes.T @ (mass @ other.shapes)) ** 2
    return {m: int(np.argmax(mac[i])) for i, m in enumerate(named)}


def _stepped(config: BridgeConfig, scour: Depths, support: str) -> tuple[dict[str, float], float]:
    """The state one spring spacing deeper at ``support`` and that step (m; negative, one
    spacing shallower, where the pile has no deeper spacing to give)."""
    depths: Mapping[str, float] = {n: depth_of(scour, n) for n in layout_of(config).names}
    step = config.mesh.element_m
    if depths[support] + step >= pile_lengths(config)[support] - step - 1e-9:
        step = -step
    return {**depths, support: depths[support] + step}, step
