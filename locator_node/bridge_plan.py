"""What the locator watches on one bridge: which mode on which sensor, and which support each
local mode reveals.

The paper's bridge keeps its tuned plan (``PLAN``: M1 on every sensor, the deck modes M2/M3 for
model updating, M4/M5/M6 each on the sensor at its anti-node). Any other bridge gets a plan from
its file (``plan_for``): M1 on every sensor (the one that carries it most strongly first), and each
support's local mode (named by the support, as ``scourwatch modes`` names it) on that support's
sensor where its shape moves most. A support without a sensor has no local mode watched: its
scour moves M1 only, so the locator can say that something is scoured but never that it is there
(its alerts name it only among candidates; ``Locator.decide`` calls it blind).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bridge_model.config import BridgeConfig
from bridge_model.fem.bridge import UX, assemble, layout_of
from bridge_model.fem.modes import solve_modes
from bridge_model.fem.support_modes import deck_modes, local_modes, named_frequencies, named_modes
from bridge_model.names import SUPPORT_TITLES, SUPPORTS


@dataclass(frozen=True)
class TrackedMode:
    mode: str
    sensor: str
    support: str | None
    """The support whose scour this mode reveals (None: global)."""
    window_s: float
    """How much free vibration to fit: M1 rings for the whole window, local modes die within ~1 s."""
    band: tuple[float, float]
    """Search band as factors of the reference frequency (scour only lowers frequencies)."""
    exclude: tuple[str, ...] = ()
    """Modes whose reference ± 3 % is left out of the band (a strong global neighbour)."""
    fs_hz: float = 250.0
    """Rate the window is decimated to before the pencil."""
    orders: tuple[int, ...] = (24, 30, 36)
    """Model orders of the stabilisation rule."""
    learning_band: tuple[float, float] | None = None
    """Search band while the baseline is learnt, as factors of the design frequency (None: the
    locator's ``LEARNING_BAND``, wide for the soil's uncertainty)."""


_M1: dict[str, Any] = dict(window_s=16.0, band=(0.45, 1.1), fs_hz=20.0, orders=(12, 16, 20))
_DECK: dict[str, Any] = dict(window_s=4.0, band=(0.85, 1.1), fs_hz=50.0, orders=(24, 30, 36))
_LOCAL: dict[str, Any] = dict(window_s=1.5, fs_hz=250.0, orders=(24, 30, 36))
LOCAL_BAND = (0.45, 1.02)
"""A local mode's search band (factors of its baseline): 5 m of scour on a soft bridge (−44 %)."""
PLAN: tuple[TrackedMode, ...] = (
    TrackedMode("M1", "S2", None, **_M1),
    TrackedMode("M1", "S1", None, **_M1),
    TrackedMode("M1", "S3", None, **_M1),
    TrackedMode("M1", "S4", None, **_M1),
    # Deck bending, for model updating only (the deck's E): M2 alone in its band at the pier
    # foot, M3 at the LHS abutment next to a stronger M2, told apart by what S4 found.
    TrackedMode("M2", "S4", None, **_DECK),
    TrackedMode("M3", "S1", None, exclude=("M2",), **_DECK),
    TrackedMode("M4", "S1", "lhs", band=LOCAL_BAND, exclude=("M2", "M3"), **_LOCAL),
    TrackedMode("M5", "S3", "rhs", band=LOCAL_BAND, exclude=("M2", "M3"), **_LOCAL),
    TrackedMode("M6", "S4", "pier", band=(0.55, 1.02), **_LOCAL),
)
"""The paper's bridge. Bands reach what 5 m of scour does on a soft bridge with re-based soil
(soil ×0.8: M1 −43 %, M4/M5 −44 %, M6 −30 %); the deck modes M2 and M3, strong at the abutment
sensors, are excluded where the window found them (or where the baseline put them)."""
LOCAL_MODE = {"lhs": "M4", "rhs": "M5", "pier": "M6"}
"""The local mode that reveals each support of the paper's bridge (paper §4.3)."""
DECISION_MODES = ("M1", "M4", "M5", "M6")
"""The paper's modes that enter the alarm and the inversion, one observation each (M1: the
sharpest sensor's)."""


@dataclass(frozen=True)
class BridgePlan:
    """One bridge's modes to watch and what each says (the locator's only bridge knowledge)."""

    config: BridgeConfig
    tracked: tuple[TrackedMode, ...]
    local_mode: dict[str, str]
    """Support → the name of its local mode (every support, watched or not)."""
    decision_modes: tuple[str, ...]
    """M1 and the local modes: the alarm's and the inversion's observations."""
    titles: dict[str, str]
    """Support → how an alert names it."""
    design_hz: dict[str, float] = field(default_factory=dict)
    """The design model's frequencies of every tracked mode (empty: the named modes')."""
    rise_is_misread: bool = False
    """A local mode risen beyond the alarm threshold is set aside, its support unseen (any other
    bridge; not on the paper's, whose committed study was made without the rule)."""
    shapes: dict[str, dict[str, float]] = field(default_factory=dict)
    """Local mode → sensor → |φ| there (the design model's horizontal shape at each sensor):
    which support's mode a pole is, read from all the sensors at once (``locator_node.shaped``;
    empty on the paper's bridge, whose sensors were placed so that each reads its own)."""

    @property
    def supports(self) -> tuple[str, ...]:
        """The bridge's supports, left to right."""
        return layout_of(self.config).names

    @property
    def support_of(self) -> dict[str, str]:
        """Local mode → the support it reveals."""
        return {mode: support for support, mode in self.local_mode.items()}

    @property
    def is_paper(self) -> bool:
        return layout_of(self.config).is_paper

    def reference_hz(self) -> dict[str, float]:
        """The design model's tracked modes, Hz: where the learning bands are centred."""
        return dict(self.design_hz) or named_frequencies(assemble(self.config))


def local_mode_names(config: BridgeConfig) -> dict[str, str]:
    """Support → the name of its local mode: M4, M6, M5 on the paper's bridge (paper §4.3), the
    support's own name on any other (as ``scourwatch modes`` names them)."""
    layout = layout_of(config)
    return dict(LOCAL_MODE) if layout.is_paper else {s: s for s in layout.names}


def paper_plan(config: BridgeConfig | None = None) -> BridgePlan:
    """The paper's bridge (``config``: its factors or scenario overrides) and its tuned plan."""
    config = config or BridgeConfig()
    assert tuple(SUPPORTS) == layout_of(config).names
    return BridgePlan(config, PLAN, local_mode_names(config), DECISION_MODES, dict(SUPPORT_TITLES))


DECK_LEARNING_BAND = (0.9, 1.1)
"""A deck mode's band while learning on another bridge: the deck's E (±10 %) and mass (±3 %) move
it by ±5 %, the soil barely; the wide band would take a column's local mode for it."""
NEIGHBOUR_BAND = (0.45, 1.3)
LOCAL_APART = 0.04
"""Another support's local mode at least this much above a local mode's own frequency is left out
of its band too (its ± 3 % then cannot cover the mode itself): close local modes of one bridge are
read at each other's sensors, and a baseline learnt on a neighbour's pole moves every later shift.
Only those above: scour lowers a mode, never into a higher neighbour's interval, but a lower
neighbour's would swallow it (1.5 m at the three-span's pier 2 hid its mode in pier 1's)."""
"""Deck modes within these factors of a local mode's frequency are its neighbours: tracked, and
left out of its band (the learning band reaches 1.3×, the detection band 0.45×)."""


def plan_for(config: BridgeConfig) -> BridgePlan:
    """The plan of any bridge: the paper's own on the paper's layout, else one built from the
    file's sensors and the design model's mode shapes (module docstring). ValueError when the
    bridge has no sensors (``scourwatch design --write`` proposes them)."""
    layout = layout_of(config)
    if layout.is_paper:
        return paper_plan(config)
    if not layout.sensors:
        raise ValueError(
            f"bridge {layout.name!r} has no sensors: add them to its file"
            " (scourwatch design --bridge FILE --noise-density D --write FILE proposes them)"
        )
    model = assemble(config)
    modes = solve_modes(model, 30)
    local = local_modes(modes, config)
    named = {**named_modes(modes, config), **deck_modes(modes)}
    f = {m: float(modes.frequencies_hz[k]) for m, k in named.items()}
    sensors = layout.sensors
    rows = [model.dof(model.mesh.sensor_node(config, s), UX) for s in sensors]
    # |φ| at each sensor per named mode (mass-normalised shapes: comparable across sensors).
    amplitude = {m: np.abs(modes.shapes[rows, k]) for m, k in named.items()}
    tracked = [
        TrackedMode("M1", sensors[i].name, None, **_M1) for i in np.argsort(-amplitude["M1"], kind="stable")
    ]
    neighbours = {
        support: tuple(
            d
            for d in named
            if d.startswith("D") and NEIGHBOUR_BAND[0] <= f[d] / f[support] <= NEIGHBOUR_BAND[1]
        )
        for support in local
    }
    decks = sorted({d for ds in neighbours.values() for d in ds}, key=f.__getitem__)
    for d in decks:
        others = tuple(e for e in decks if e != d and 0.8 <= f[e] / f[d] <= 1.15)
        best = int(np.argmax(amplitude[d]))
        tracked.append(
            TrackedMode(
                d, sensors[best].name, None, exclude=others, learning_band=DECK_LEARNING_BAND, **_DECK
            )
        )
    for support in layout.names:
        on = [i for i, s in enumerate(sensors) if s.support == support]
        if not on:
            continue
        best = max(on, key=lambda i: amplitude[support][i])
        apart = tuple(o for o in layout.names if f[o] / f[support] - 1.0 >= LOCAL_APART)
        tracked.append(
            TrackedMode(
                support,
                sensors[best].name,
                support,
                band=LOCAL_BAND,
                exclude=neighbours[support] + apart,
                **_LOCAL,
            )
        )
    titles = {s.name: s.title for s in layout.supports}
    design = {m: f[m] for m in ("M1", *decks, *layout.names)}
    shapes = {m: {s.name: float(a) for s, a in zip(sensors, amplitude[m], strict=True)} for m in layout.names}
    return BridgePlan(
        config, tuple(tracked), local_mode_names(config), ("M1", *layout.names), titles, design,
        rise_is_misread=True, shapes=shapes,
    )  # fmt: skip
