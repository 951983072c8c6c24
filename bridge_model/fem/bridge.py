"""Mesh, assembly and scour of the two-span integral bridge on Winkler springs (SPEC §1).

Layout (y up, ground = pile heads at y = 0): a deck at y = H from x = 0 to 2·span; at each support
(LHS abutment x = 0, pier x = span, RHS abutment x = 2·span) a column from the ground up to the
deck, rigidly framed into it, over one lumped pile line reaching y = −L_pile. One lateral and one
vertical spring (a *pair*) sits at every pile node below the head; each spring is a 2-DOF element
whose far end is grounded. Scour of depth d (any real number of metres) removes every pair whose
tributary length (z − Δz, z] lies above the scoured bed and keeps the buried fraction (z − d)/Δz of
the pair at the scour front (``config.buried_fraction``). DOF count: each remaining spring keeps
its grounded far end, so ``dof_total`` = 861 − 2 × (pairs removed), pairs removed = ⌊d/Δz⌋ at each
support (the front pair stays while any of it is buried); ``dof_active`` stays 678, since grounded
ends are eliminated.

A bridge's :class:`~bridge_model.config.Factors` scale the design model: E (EI and EA) of the
deck and of the substructure, every member's mass, every spring. With the 'rebased' soil profile
the springs below the bed take the stiffness of depth z − d (API sand curves from the new ground).
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from bridge_model.config import (
    BridgeConfig,
    Depths,
    FrozenGround,
    ScourState,
    Section,
    SensorSpec,
    buried_fraction,
    check_depths,
    depth_of,
)
from bridge_model.fem.assembly import assemble_frames, keep_dofs, reduce
from bridge_model.fem.soil import lateral_stiffness, vertical_stiffness
from bridge_model.layout import BridgeLayout, SupportLayout, paper_layout
from bridge_model.names import SUPPORTS

UX, UY, RZ = 0, 1, 2
"""Per-node DOF offsets: horizontal, vertical, rotation."""

GROUPS: tuple[str, ...] = ("deck", *SUPPORTS)
"""Member groups: the deck and, per support, its column plus piles."""


@dataclass(frozen=True)
class Element:
    i: int
    j: int
    section: Section
    group: str
    member: str
    """'deck', 'column' or 'pile'."""


@dataclass(frozen=True)
class Spring:
    node: int
    direction: int
    """UX for a lateral spring, UY for a vertical one."""
    stiffness: float
    """N/m."""
    support: str
    depth_m: float
    """Depth below the pile head (original ground), m."""


@dataclass(frozen=True)
class Mesh:
    """Nodes, frame elements and the full set of spring pairs (before scour)."""

    xy: NDArray[np.float64]
    """Node coordinates (n × 2), m."""
    group: NDArray[np.str_]
    """Member group of each node (deck nodes at a support top belong to the deck)."""
    elements: tuple[Element, ...]
    springs: tuple[Spring, ...]
    toe_nodes: dict[str, int]

    @property
    def n_nodes(self) -> int:
        return len(self.xy)

    def sensor_node(self, config: BridgeConfig, sensor: SensorSpec) -> int:
        """The mesh node of a sensor: on its support's column, ``height_m`` above the pile head."""
        layout = layout_of(config)
        try:
            support = layout.support(sensor.support)
            return self.node_at(support.x_m, layout.deck_level_m - support.column_height_m + sensor.height_m)
        except (KeyError, ValueError) as exc:
            raise ValueError(f"sensor {sensor.name}: {exc}") from None

    @property
    def deck_nodes(self) -> range:
        """The deck's nodes, left to right (they come first)."""
        return range(int(np.sum(self.group == "deck")))

    def node_at(self, x: float, y: float) -> int:
        """Index of the mesh node at (x, y), m; ValueError if there is none there."""
        d = np.hypot(self.xy[:, 0] - x, self.xy[:, 1] - y)
        k = int(np.argmin(d))
        if d[k] > 1e-6:
            raise ValueError(f"no mesh node at x = {x} m, y = {y} m (nearest is {d[k]:.3g} m away)")
        return k


def build_mesh(config: BridgeConfig) -> Mesh:
    """The frame nodes and elements of the bridge's layout, and every spring pair before scour."""
    layout, h = layout_of(config), config.mesh.element_m
    level = layout.deck_level_m
    xy: list[tuple[float, float]] = []
    group: list[str] = []
    elements: list[Element] = []

    x0 = layout.supports[0].x_m
    n_deck = round(layout.deck_length_m / h)
    for k in range(n_deck + 1):
        xy.append((x0 + k * h, level))
        group.append("deck")
    for k in range(n_deck):
        elements.append(Element(k, k + 1, layout.deck, "deck", "deck"))

    springs: list[Spring] = []
    toe_nodes: dict[str, int] = {}
    for s in layout.supports:
        top, head = round((s.x_m - x0) / h), level - s.column_height_m
        # Column nodes from the pile head up to one element below the deck.
        col = []
        for k in range(round(s.column_height_m / h)):
            col.append(len(xy))
            xy.append((s.x_m, head + k * h))
            group.append(s.name)
        for a, b in itertools.pairwise([*col, top]):
            elements.append(Element(a, b, s.column, s.name, "column"))
        # Pile nodes below the head, each carrying a spring pair.
        n_pile = round(s.pile_length_m / h)
        pile = []
        for k in range(1, n_pile + 1):
            pile.append(len(xy))
            xy.append((s.x_m, head - k * h))
            group.append(s.name)
        for a, b in itertools.pairwise([*reversed(pile), col[0]]):
            elements.append(Element(a, b, s.pile, s.name, "pile"))
        depths = h * np.arange(1, n_pile + 1, dtype=np.float64)
        k_lat, k_ver = spring_stiffness(s, depths, h)
        for node, z, kl, kv in zip(pile, depths, k_lat, k_ver, strict=True):
            springs.append(Spring(node, UX, float(kl), s.name, float(z)))
            springs.append(Spring(node, UY, float(kv), s.name, float(z)))
        toe_nodes[s.name] = pile[-1]

    return Mesh(
        xy=np.array(xy, dtype=float),
        group=np.array(group),
        elements=tuple(elements),
        springs=tuple(springs),
        toe_nodes=toe_nodes,
    )


def layout_of(config: BridgeConfig) -> BridgeLayout:
    """The bridge file's layout, else the paper's bridge from Table 1 and the geometry."""
    return config.bridge if config.bridge is not None else paper_layout(config)


def spring_stiffness(
    support: SupportLayout,
    depth_m: NDArray[np.float64],
    spacing_m: float,
    soil_depth_m: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lateral and vertical spring stiffness (N/m) at ``depth_m``: each spring takes the soil of
    its layer (by where it is) in the API formulas at ``soil_depth_m`` (default: the same depth;
    the rebased profile's depth below the scoured bed)."""
    z_soil = depth_m if soil_depth_m is None else soil_depth_m
    k_lat, k_ver = np.zeros(len(depth_m)), np.zeros(len(depth_m))
    for soil, mask in support.soils_at(depth_m):
        k_lat[mask] = lateral_stiffness(soil, z_soil[mask], spacing_m)
        k_ver[mask] = vertical_stiffness(soil, z_soil[mask], spacing_m)
    return k_lat, k_ver


@dataclass(frozen=True)
class BridgeModel:
    """The assembled model for one scour state: sparse K and M over the active DOFs.

    DOF bookkeeping follows the paper: ``dof_total`` counts the 3 DOFs of every frame node plus
    the grounded far end of every remaining spring (861 with no scour); ``dof_active`` is what
    remains after the grounded ends and the pile-toe vertical restraints are eliminated.
    """

    config: BridgeConfig
    scour: Depths
    mesh: Mesh
    springs: tuple[Spring, ...]
    """The spring pairs that remain after scour."""
    K: sp.csc_matrix
    """Stiffness over active DOFs, N/m."""
    M: sp.csc_matrix
    """Consistent mass over active DOFs, kg."""
    active: NDArray[np.int64]
    """Structural DOF number (3·node + offset) of each active DOF."""
    dof_total: int

    @property
    def dof_active(self) -> int:
        return len(self.active)

    @cached_property
    def _active_index(self) -> NDArray[np.int64]:
        index = np.full(3 * self.mesh.n_nodes, -1, dtype=np.int64)
        index[self.active] = np.arange(len(self.active))
        return index

    def dof(self, node: int, offset: int) -> int:
        """Active DOF index of a node's ux / uy / θ; ValueError if restrained."""
        k = int(self._active_index[3 * node + offset])
        if k < 0:
            raise ValueError(f"DOF {offset} of node {node} is restrained")
        return k

    @cached_property
    def dof_group(self) -> NDArray[np.str_]:
        """Member group of each active DOF."""
        return self.mesh.group[self.active // 3]

    @cached_property
    def dof_offset(self) -> NDArray[np.int64]:
        """UX, UY or RZ for each active DOF."""
        return self.active % 3


def scoured_springs(config: BridgeConfig, mesh: Mesh, scour: Depths) -> tuple[Spring, ...]:
    """The spring pairs that remain under ``scour``, with this bridge's stiffnesses.

    Below the bed a spring keeps its design stiffness (original profile) or that of depth z − d
    (rebased); the front pair keeps its buried fraction; everything times the soil factor, and
    a frozen layer's share of a spring times the frost factor (``FrozenGround``).
    """
    f = config.factors
    h = config.mesh.element_m
    out: list[Spring] = []
    for support in layout_of(config).supports:
        own = [s for s in mesh.springs if s.support == support.name]
        z = np.array([s.depth_m for s in own])
        d = depth_of(scour, support.name)
        fraction = buried_fraction(config, d, z)
        z_soil = np.maximum(z - d, 0.0) if f.soil_profile == "rebased" else z
        k_lat, k_ver = spring_stiffness(support, z, h, z_soil)
        k = {UX: k_lat, UY: k_ver}
        frost = config.frozen.stiffening(support.name, z, h)
        for n, s in enumerate(own):
            if fraction[n] > 1e-9:
                stiffness = float(k[s.direction][n] * fraction[n] * frost[n] * f.soil_stiffness_factor)
                out.append(Spring(s.node, s.direction, stiffness, support.name, s.depth_m))
    return tuple(out)


@lru_cache(maxsize=16)
def _frame(config: BridgeConfig) -> tuple[Mesh, sp.csr_matrix, sp.csr_matrix]:
    """Mesh and frame K, M over the structural DOFs of one bridge: scour changes only springs, so
    the inversion's and the model update's many solves share this (cached per config)."""
    mesh = build_mesh(config)
    E, rho = config.material.E, config.material.rho
    f = config.factors
    K_frame, M_frame = assemble_frames(
        mesh.xy,
        [(e.i, e.j) for e in mesh.elements],
        EA=[E * f.E_factor(e.member) * e.section.rho_A / rho for e in mesh.elements],
        EI=[f.E_factor(e.member) * e.section.EI for e in mesh.elements],
        rho_A=[f.mass_factor * e.section.rho_A for e in mesh.elements],
    )
    return mesh, K_frame.tocsr(), M_frame.tocsr()


def frame_stiffness(config: BridgeConfig) -> sp.csr_matrix:
    """The members' stiffness (no springs) over every structural DOF: what scales with E."""
    return _frame(dataclasses.replace(config, frozen=FrozenGround()))[1]


def assemble(config: BridgeConfig, scour: Depths | None = None) -> BridgeModel:
    """Assemble K and M for a scour state (any depth per support) of this bridge (its factors).

    Each spring is a 2-DOF element whose far end is grounded: the full system counts that end as a
    DOF of its own after the structural ones (the paper's 861 DOFs before elimination), and
    eliminating it leaves the spring's stiffness on its node's diagonal.
    """
    scour = ScourState() if scour is None else scour
    if isinstance(scour, ScourState):
        scour.validate_for(config)
    else:
        check_depths(config, scour)
    mesh, K_frame, M_frame = _frame(dataclasses.replace(config, frozen=FrozenGround()))  # springs only
    n_struct = 3 * mesh.n_nodes
    springs = scoured_springs(config, mesh, scour)
    dof_total = n_struct + len(springs)
    near = np.array([3 * s.node + s.direction for s in springs], dtype=np.int64)
    k_spring = np.array([s.stiffness for s in springs])
    K_spring = sp.coo_matrix((k_spring, (near, near)), shape=(n_struct, n_struct))
    toe = [3 * node + UY for node in mesh.toe_nodes.values()]
    keep = keep_dofs(n_struct, toe)
    return BridgeModel(
        config, scour, mesh, springs, reduce(K_frame + K_spring, keep), reduce(M_frame, keep), keep, dof_total
    )
