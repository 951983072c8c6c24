"""Where a bridge's members, supports and sensors are (SPEC §10): the paper's bridge or any other.

One deck level; support k at x = the sum of the spans left of it, its column from its pile head
(deck level − column height) up to the deck, its pile line below the head. The FE builder
(``bridge_model.fem.bridge``) reads only this, so the paper's bridge (``paper_layout``, from
Table 1 and §2) and a bridge file (``bridge_model.bridge_file``) are meshed by the same code.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from bridge_model.config import DEFAULT_SENSORS, BridgeConfig, Section, SensorSpec, Soil
from bridge_model.names import SUPPORT_TITLES

PAPER_CATEGORY: dict[str, str] = {"lhs": "lhs_abutment", "pier": "pier", "rhs": "rhs_abutment"}
"""The paper's energy-category names of its supports (``modes.CATEGORIES``)."""


@dataclass(frozen=True)
class SoilLayer:
    """Soil from the layer above (or the pile head) down to ``to_m`` below the pile head."""

    to_m: float
    soil: Soil


@dataclass(frozen=True)
class SupportLayout:
    """One support: its column over its pile line, and the soil around the piles."""

    name: str
    title: str
    x_m: float
    """Horizontal position, m from the left end of the deck."""
    column_height_m: float
    """Deck level above this support's pile head, m."""
    column: Section
    pile: Section
    pile_length_m: float
    soil: Soil
    layers: tuple[SoilLayer, ...] = ()
    """Optional layers from the pile head down (the deepest reaches the pile toe)."""
    freezes: bool = False
    """Its ground can freeze (an abutment on the bank, not a pier in the river)."""

    def soils_at(self, depth_m: NDArray[np.float64]) -> list[tuple[Soil, NDArray[np.bool_]]]:
        """(soil, mask of ``depth_m``) pairs: each depth takes the first layer whose ``to_m`` ≥ it
        (SPEC §10), or the support's soil without layers."""
        z = np.asarray(depth_m, dtype=float)
        if not self.layers:
            return [(self.soil, np.ones(z.shape, dtype=bool))]
        out, above = [], np.zeros(z.shape, dtype=bool)
        for layer in self.layers:
            mask = (z <= layer.to_m + 1e-9) & ~above
            out.append((layer.soil, mask))
            above |= mask
        out[-1] = (out[-1][0], out[-1][1] | ~above)  # below the deepest layer: the deepest soil
        return out


@dataclass(frozen=True)
class BridgeLayout:
    """Deck, supports left to right, and sensors of one bridge."""

    name: str
    deck: Section
    supports: tuple[SupportLayout, ...]
    sensors: tuple[SensorSpec, ...] = ()

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.supports)

    @property
    def deck_level_m(self) -> float:
        """The deck's height above the lowest pile head (the tallest column), m."""
        return max(s.column_height_m for s in self.supports)

    @property
    def deck_length_m(self) -> float:
        return self.supports[-1].x_m - self.supports[0].x_m

    @property
    def spans_m(self) -> tuple[float, ...]:
        return tuple(b.x_m - a.x_m for a, b in zip(self.supports, self.supports[1:], strict=False))

    def support(self, name: str) -> SupportLayout:
        for s in self.supports:
            if s.name == name:
                return s
        raise KeyError(f"{name!r} is not a support of {self.name} (its supports: {', '.join(self.names)})")

    def category(self, name: str) -> str:
        """The energy category of a support's column and piles: the paper's names on the paper's
        bridge (``lhs_abutment`` …), the support's own name on any other."""
        return PAPER_CATEGORY[name] if self.is_paper else name

    def mirrored(self) -> BridgeLayout:
        """The same bridge seen from its other end (supports right to left, each at deck length −
        x): a truck crossing it left to right crosses this one right to left."""
        length, first = self.deck_length_m, self.supports[0].x_m
        flipped = tuple(replace(s, x_m=first + length - (s.x_m - first)) for s in reversed(self.supports))
        return replace(self, supports=flipped)

    @property
    def is_paper(self) -> bool:
        """Laid out as the paper's bridge: supports lhs, pier, rhs (M1–M6 are defined on it)."""
        return self.names == ("lhs", "pier", "rhs")


def paper_layout(config: BridgeConfig) -> BridgeLayout:
    """The paper's two-span bridge from ``config``'s Table 1 sections and geometry."""
    g, s = config.geometry, config.sections
    supports = tuple(
        SupportLayout(
            name=name,
            title=SUPPORT_TITLES[name],
            x_m=x,
            column_height_m=g.column_height_m,
            column=s.column(name),
            pile=s.pile(name),
            pile_length_m=g.pile_length_m,
            soil=config.soil,
            freezes=name != "pier",
        )
        for name, x in g.support_x.items()
    )
    return BridgeLayout("the paper's two-span bridge", s.deck, supports, DEFAULT_SENSORS)
