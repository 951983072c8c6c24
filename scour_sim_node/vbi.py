"""A vehicle pass over the bridge: iterative vehicle–bridge interaction, streamed in sample blocks.

The bridge is integrated in the coordinates of *all* its modes (full order: every one of the
678 active DOFs is a mode here), where Wilson-θ decouples exactly: M, C = αM + βK and the
effective stiffness K̂ are all diagonal, so "factorising K̂ once per scour state" is the one
eigen-decomposition, and a step costs O(n) plus the contact terms. The result equals the
physical-coordinate scheme to round-off (tests/unit/scour_sim_node/test_vbi.py checks it against
DirectStepper).

Coupling (paper §2.3): within each step the truck is advanced on the road plus deck deflection under
its tyres, its tyre forces are applied to the deck through the Hermite shape functions of the
element under each axle, and the two are iterated until the largest change of deck vertical
displacement (over every deck node) is below ``vbi_tolerance`` of the largest deck displacement.
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, fields, replace
from functools import lru_cache
from typing import Any

import numba
import numpy as np
import scipy.linalg
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from bridge_model.config import BridgeConfig, Depths, depths_dict
from bridge_model.fem.bridge import RZ, UX, UY, BridgeModel, assemble, layout_of
from bridge_model.fem.modes import rayleigh_coefficients, rayleigh_damping_ratio
from msgs_schema.contract import AXLE_ENTRY, AXLE_EXIT
from scour_sim_node.config import PassSpec, SimulationConfig, VehicleConfig
from scour_sim_node.integrate import DirectStepper, Scheme, modal_operator
from scour_sim_node.road import RoadProfile, generate_profile
from scour_sim_node.vehicle import Vehicle

Array = NDArray[np.float64]
TINY = 1e-150
"""Modal states below this (|q| + |q̇| + |q̈|) are flushed to zero (see _run_steps)."""
ABS_TOL_M = 1e-12
"""Absolute floor of the VBI convergence test, m (the deck is at rest when the first axle arrives)."""


@dataclass(frozen=True)
class BridgeDynamics:
    """Everything a pass needs from one scour state, computed once and cached."""

    model: BridgeModel
    omega: Array
    """All circular frequencies, rad/s, ascending."""
    zeta: Array
    alpha: float
    beta: float
    A: Array
    """Per-mode step operator, laid out (3, 3, n_modes) so the mode loop is contiguous."""
    B0: Array
    """(3, n_modes): state response to the modal force at the start of the step."""
    B1: Array
    """(3, n_modes): … to the modal force at the end of the step."""
    phi_deck_uy: Array
    """Deck node vertical displacement per unit modal coordinate (n_deck_nodes × n_modes)."""
    phi_deck_rz: Array
    phi_sensor: Array
    """Sensor horizontal displacement per unit modal coordinate (n_sensors × n_modes)."""
    phi: Array
    """Every mode shape (active DOFs × modes, mass-normalised): the bridge's physical state."""
    d_uy: Array
    """Deck vertical displacement change per unit vertical force at a deck node, within one step."""
    d_rz: Array
    """… per unit moment at a deck node."""
    sensor_nodes: tuple[int, ...]
    element_m: float
    deck_length_m: float

    @property
    def kernel_bridge(self) -> tuple[Any, ...]:
        """What the compiled kernel needs of the bridge, in its order."""
        return (self.A, self.B0, self.B1, self.phi_deck_uy, self.phi_deck_rz, self.phi_sensor,
                self.d_uy, self.d_rz, self.deck_length_m, self.element_m)  # fmt: skip


@lru_cache(maxsize=8)
def bridge_dynamics(config: BridgeConfig, scour: Depths, sim: SimulationConfig) -> BridgeDynamics:
    """The modal basis and step operators of one scour state, on one BLAS thread: a multi-threaded
    eigen-solve rounds differently (1e-9), and the same scenario and seed must give the same bag
    in a node, a test or a study worker, whatever their thread count."""
    with threadpool_limits(1):
        return _bridge_dynamics(config, scour, sim)


def _bridge_dynamics(config: BridgeConfig, scour: Depths, sim: SimulationConfig) -> BridgeDynamics:
    model = assemble(config, scour)
    K, M = model.K.toarray(), model.M.toarray()
    w2, phi = scipy.linalg.eigh(K, M)
    if w2[0] <= 0:
        raise ValueError(
            f"scour {depths_dict(scour)}: the model is a mechanism (lowest eigenvalue {w2[0]:.3g})"
        )
    omega = np.sqrt(w2)
    alpha, beta = rayleigh_coefficients(omega[0], omega[1], config.damping_ratio)
    zeta = rayleigh_damping_ratio(omega, alpha, beta)
    A, B0, B1 = modal_operator(omega, zeta, Scheme.make(sim.integrator, sim.dt, sim.theta))

    mesh = model.mesh
    uy = np.array([model.dof(n, UY) for n in mesh.deck_nodes])
    rz = np.array([model.dof(n, RZ) for n in mesh.deck_nodes])
    sensor_nodes = [mesh.sensor_node(config, s) for s in sim.sensors]
    ux = np.array([model.dof(n, UX) for n in sensor_nodes])
    phi_uy, phi_rz = phi[uy], phi[rz]
    h = B1[:, 0]  # displacement response to a unit modal force at the end of a step
    return BridgeDynamics(
        model=model,
        omega=omega,
        zeta=zeta,
        alpha=alpha,
        beta=beta,
        A=np.ascontiguousarray(A.transpose(1, 2, 0)),
        B0=np.ascontiguousarray(B0.T),
        B1=np.ascontiguousarray(B1.T),
        phi_deck_uy=np.ascontiguousarray(phi_uy),
        phi_deck_rz=np.ascontiguousarray(phi_rz),
        phi_sensor=np.ascontiguousarray(phi[ux]),
        phi=phi,
        d_uy=np.ascontiguousarray((phi_uy * h) @ phi_uy.T),
        d_rz=np.ascontiguousarray((phi_uy * h) @ phi_rz.T),
        sensor_nodes=tuple(sensor_nodes),
        element_m=config.mesh.element_m,
        deck_length_m=layout_of(config).deck_length_m,
    )


@dataclass
class PassBlock:
    """Consecutive samples of a pass. Row j is sample ``start + j``, at time t[j]."""

    start: int
    t: Array
    accel: Array
    """Horizontal acceleration at each sensor, m/s² (rows × sensors)."""
    disp: Array
    """Horizontal displacement at each sensor, m."""
    axle_x: Array
    """Front and rear axle positions along the deck, m (rows × 2)."""
    contact_force: Array
    """Downward tyre forces on the surface, N (rows × 2)."""
    deck_deflection: Array
    """Vertical deck displacement under each axle, m (0 while the axle is off the deck)."""
    vbi_iterations: NDArray[np.int32]
    """Coupling iterations taken at each step (0 where no axle is on the deck)."""

    def __len__(self) -> int:
        return len(self.t)


@dataclass
class PassResult:
    t: Array
    accel: Array
    disp: Array
    axle_x: Array
    contact_force: Array
    deck_deflection: Array
    vbi_iterations: NDArray[np.int32]
    meta: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_block(cls, whole: PassBlock, meta: dict[str, Any]) -> PassResult:
        """The arrays of one block spanning the whole pass, with the pass's metadata."""
        arrays = {f.name: getattr(whole, f.name) for f in fields(PassBlock) if f.name != "start"}
        return cls(**arrays, meta=meta)

    @property
    def departure_time(self) -> float:
        return float(self.meta["departure_time_s"])

    def save_npz(self, path: str) -> None:
        np.savez_compressed(
            path,
            t=self.t,
            accel=self.accel,
            disp=self.disp,
            departure_time=self.departure_time,
            axle_x=self.axle_x,
            contact_force=self.contact_force,
            deck_deflection=self.deck_deflection,
            vbi_iterations=self.vbi_iterations,
            meta=json.dumps(self.meta),
        )


class Pass:
    """One crossing, ready to run: ``blocks(n)`` streams it, ``run()`` returns whole arrays."""

    def __init__(
        self,
        spec: PassSpec,
        bridge: BridgeConfig | None = None,
        sim: SimulationConfig | None = None,
        vehicle: VehicleConfig | None = None,
    ) -> None:
        self.spec = spec
        self.bridge_config = bridge or BridgeConfig()
        self.sim = sim or SimulationConfig()
        spec.scour.validate_for(self.bridge_config)
        self.vehicle = Vehicle.from_config((vehicle or VehicleConfig()).scaled(spec.mass_factor))
        frame = self.bridge_config
        if spec.reversed:  # right to left = left to right over the bridge seen from its other end
            frame = replace(frame, bridge=layout_of(frame).mirrored())
        self.dyn = bridge_dynamics(frame, spec.scour, self.sim)
        """The model the truck crosses left to right (for a right-to-left pass, the mirrored one)."""

        v = spec.speed_m_per_s
        L = layout_of(self.bridge_config).deck_length_m
        wb = self.vehicle.config.wheelbase_m
        self.x_front0 = -self.sim.approach_m
        self.times = {
            "front_enters_s": self.sim.approach_m / v,
            "rear_enters_s": (self.sim.approach_m + wb) / v,
            "front_leaves_s": (self.sim.approach_m + L) / v,
            "rear_leaves_s": (self.sim.approach_m + L + wb) / v,
        }
        self.departure_time = self.times["rear_leaves_s"]
        self.n_samples = math.ceil((self.departure_time + self.sim.free_vibration_s) / self.sim.dt) + 1
        rng = np.random.default_rng(spec.seed)
        self.road: RoadProfile = generate_profile(
            spec.road_class, self.x_front0 - wb - 1.0, L + wb + v * self.sim.free_vibration_s + 1.0, rng
        )
        stepper = DirectStepper(
            self.vehicle.M,
            self.vehicle.C,
            self.vehicle.K,
            Scheme.make(self.sim.integrator, self.sim.dt, self.sim.theta),
        )
        Av, B0v, B1v = (np.ascontiguousarray(x) for x in stepper.operator())
        veh = self.vehicle
        self._truck = (Av, B0v, B1v, veh.axle_offsets, veh.tyre_stiffness, veh.static_axle_loads)
        """The kernel's truck: step operator (12 states), axle offsets, tyre stiffness, static loads."""
        self._road = (self.road.x0_m, self.road.spacing_m, self.road.heights_m)
        self._vbi = (self.sim.vbi_tolerance, self.sim.vbi_max_iterations, ABS_TOL_M)

    @property
    def duration_s(self) -> float:
        return (self.n_samples - 1) * self.sim.dt

    def meta(self, iterations: NDArray[np.int32] | None = None) -> dict[str, Any]:
        m: dict[str, Any] = {
            "speed_kmh": self.spec.speed_kmh,
            "road_class": self.spec.road_class,
            "seed": self.spec.seed,
            "mass_factor": self.spec.mass_factor,
            "direction": self.spec.direction,
            "scour_m": self.spec.scour.as_dict(),
            "dt_s": self.sim.dt,
            "sample_rate_hz": 1.0 / self.sim.dt,
            "integrator": self.sim.integrator,
            "theta": self.sim.theta,
            "approach_m": self.sim.approach_m,
            "free_vibration_s": self.sim.free_vibration_s,
            "vbi_tolerance": self.sim.vbi_tolerance,
            "sensors": [
                {"name": s.name, "support": s.support, "height_m": s.height_m} for s in self.sim.sensors
            ],
            "n_samples": self.n_samples,
            "departure_time_s": self.departure_time,
            **self.times,
            "dof_total": self.dyn.model.dof_total,
            "dof_active": self.dyn.model.dof_active,
            "rayleigh_alpha": self.dyn.alpha,
            "rayleigh_beta": self.dyn.beta,
        }
        if iterations is not None:
            coupled = iterations[iterations > 0]
            m["vbi_steps_coupled"] = int(coupled.size)
            m["vbi_mean_iterations"] = float(coupled.mean()) if coupled.size else 0.0
            m["vbi_max_iterations"] = int(coupled.max()) if coupled.size else 0
            m["vbi_unconverged_steps"] = self.unconverged_steps
        return m

    def blocks(self, block_size: int = 1000) -> Iterator[PassBlock]:
        """Stream the pass as blocks of ``block_size`` samples (the last may be shorter)."""
        if block_size < 1:
            raise ValueError(f"block_size = {block_size}: must be ≥ 1")
        d = self.dyn
        n_modes = d.omega.size
        n_s = len(self.sim.sensors)
        q = np.zeros((3, n_modes))
        f_prev = np.zeros(n_modes)
        veh = self.vehicle
        x_axles0 = self.x_front0 + veh.axle_offsets
        r0 = self.road.height(x_axles0)
        z0 = np.linalg.solve(veh.K, veh.road_force(r0))  # at rest, in equilibrium on the road
        z = np.concatenate([z0, np.zeros(8)])
        fv_prev = veh.road_force(r0)
        contact = veh.contact_forces(np.asarray(z0[2:], dtype=np.float64), r0)
        flags = np.zeros(2, dtype=np.int64)  # [bridge has been loaded, unconverged VBI steps]
        self.modal_state = q
        """The bridge's modal (q, q̇, q̈) after the last sample computed (updated in place)."""
        self.unconverged_steps = 0
        # Sample 0 is the initial state: bridge at rest.
        first = self._physical(
            PassBlock(
                0,
                np.zeros(1),
                np.zeros((1, n_s)),
                np.zeros((1, n_s)),
                x_axles0[None, :].copy(),
                contact[None, :].copy(),
                np.zeros((1, 2)),
                np.zeros(1, dtype=np.int32),
            )
        )
        pending = [first]
        n_pending = 1
        next_step = 0  # computes sample next_step + 1
        total_steps = self.n_samples - 1
        chunk = max(block_size, 2048)
        start = 0
        while True:
            while n_pending < block_size and next_step < total_steps:
                m = min(chunk, total_steps - next_step)
                acc = np.empty((m, n_s))
                dsp = np.empty((m, n_s))
                ax = np.empty((m, 2))
                pf = np.empty((m, 2))
                wd = np.empty((m, 2))
                it = np.empty(m, dtype=np.int32)
                _run_steps(
                    (next_step, m, self.sim.dt, self.x_front0, self.spec.speed_m_per_s),
                    self._road,
                    d.kernel_bridge,
                    self._truck,
                    (q, f_prev, z, fv_prev, contact, flags),
                    self._vbi,
                    (acc, dsp, ax, pf, wd, it),
                )
                t = (next_step + 1 + np.arange(m, dtype=np.float64)) * self.sim.dt
                pending.append(self._physical(PassBlock(next_step + 1, t, acc, dsp, ax, pf, wd, it)))
                n_pending += m
                next_step += m
                self.unconverged_steps = int(flags[1])
            if n_pending == 0:
                return
            merged = _concat(pending) if len(pending) > 1 else pending[0]
            take = min(block_size, len(merged))
            yield _slice(merged, 0, take, start)
            start += take
            rest = _slice(merged, take, len(merged), start)
            pending = [rest] if len(rest) else []
            n_pending = len(rest)

    def _physical(self, block: PassBlock) -> PassBlock:
        """A block computed on the mirrored bridge (right-to-left pass) in the bridge's own frame:
        longitudinal motion and axle positions flip; forces and vertical motion do not."""
        if not self.spec.reversed:
            return block
        length = self.dyn.deck_length_m
        return replace(block, accel=-block.accel, disp=-block.disp, axle_x=length - block.axle_x)

    def departure_state(self) -> tuple[Array, Array, int]:
        """The bridge's physical displacement and velocity (active DOFs of ``self.dyn.model``, the
        mirrored model for a right-to-left pass) at the first sample after
        the rear axle has left (at the very instant it still presses on the deck's end), and that
        sample's index: where the free vibration starts. Runs the pass that far."""
        short = copy.copy(self)  # the same road, truck and bridge, stopped at the departure
        short.n_samples = min(self.n_samples, math.floor(self.departure_time / self.sim.dt + 1e-9) + 2)
        for _ in short.blocks(block_size=1 << 16):
            pass
        q = short.modal_state
        return self.dyn.phi @ q[0], self.dyn.phi @ q[1], short.n_samples - 1

    def axle_crossings(self) -> list[tuple[int, int, float]]:
        """(end, axle, time_s) of every axle over the strips at the deck ends (contract.AXLE_ENTRY
        at x = 0, AXLE_EXIT at x = deck length), in time order: what an axle detector feels."""
        v = self.spec.speed_m_per_s
        L = layout_of(self.bridge_config).deck_length_m
        out = []
        for k, offset in enumerate(self.vehicle.axle_offsets):
            out.append((AXLE_ENTRY, k, float((-self.x_front0 - offset) / v)))
            out.append((AXLE_EXIT, k, float((-self.x_front0 + L - offset) / v)))
        return sorted(out, key=lambda c: c[2])

    def run(self, progress: Callable[[int], None] | None = None, block_size: int = 1 << 16) -> PassResult:
        """The whole pass as arrays (t, accel, disp, … and meta); ``progress(n)`` hears each block's
        sample count as it is computed (a progress bar)."""
        blocks = []
        for b in self.blocks(block_size=block_size):
            blocks.append(b)
            if progress is not None:
                progress(len(b))
        whole = _concat(blocks)
        return PassResult.from_block(whole, self.meta(whole.vbi_iterations))


def warm_up() -> None:
    """Compile (or load from the cache) the numba kernel once, so that node processes started
    together do not each compile it at the same time."""
    Pass(
        PassSpec(speed_kmh=200.0, road_class="smooth"),
        sim=SimulationConfig(approach_m=0.0, free_vibration_s=0.0),
    ).run()


def free_vibration(
    dyn: BridgeDynamics, q0: Array, n_steps: int, dt: float, qd0: Array | None = None
) -> tuple[Array, Array]:
    """Free decay of the bridge from modal displacement q0 (and velocity qd0), no vehicle.

    Runs the same compiled kernel as a pass; returns sensor (accel, disp), each (n_steps + 1) × sensors.
    """
    n = dyn.omega.size
    q = np.zeros((3, n))
    q[0] = q0
    if qd0 is not None:
        q[1] = qd0
    q[2] = -(dyn.omega**2) * q[0] - 2.0 * dyn.zeta * dyn.omega * q[1]
    n_s = dyn.phi_sensor.shape[0]
    acc, dsp = np.empty((n_steps, n_s)), np.empty((n_steps, n_s))
    unused = np.empty((n_steps, 2))
    it = np.empty(n_steps, dtype=np.int32)
    _run_steps(
        (0, n_steps, dt, -1e12, 0.0),
        (0.0, 1.0, np.zeros(2)),
        dyn.kernel_bridge,
        _parked_truck(),
        (q, np.zeros(n), np.zeros(12), np.zeros(4), np.zeros(2), np.array([1, 0])),
        (0.01, 1, ABS_TOL_M),
        (acc, dsp, unused, unused.copy(), unused.copy(), it),
    )
    first_acc = dyn.phi_sensor @ (
        -(dyn.omega**2) * q0 - 2.0 * dyn.zeta * dyn.omega * (qd0 if qd0 is not None else 0.0)
    )
    return np.vstack([first_acc, acc]), np.vstack([dyn.phi_sensor @ q0, dsp])


def _parked_truck() -> tuple[Array, ...]:
    """A massless truck parked 10⁹ km before the bridge: the kernel's free vibration (flags[0] = 1
    keeps the bridge moving; no axle ever reaches the deck, so nothing of the truck is used)."""
    zero12 = np.zeros((12, 12))
    return (zero12, zero12[:, :4], zero12[:, :4], np.zeros(2), np.zeros(2), np.zeros(2))


def _concat(blocks: list[PassBlock]) -> PassBlock:
    arrays = {f.name: np.concatenate([getattr(b, f.name) for b in blocks]) for f in fields(PassBlock)[1:]}
    return PassBlock(blocks[0].start, **arrays)


def _slice(b: PassBlock, i: int, j: int, start: int) -> PassBlock:
    return PassBlock(start, **{f.name: getattr(b, f.name)[i:j] for f in fields(PassBlock)[1:]})


@numba.njit(cache=True)
def road_height_at(x0: float, dx: float, h: Array, x: float) -> float:
    s = (x - x0) / dx
    if s <= 0.0:
        return h[0]
    j = int(s)
    if j >= h.size - 1:
        return h[h.size - 1]
    w = s - j
    return h[j] * (1.0 - w) + h[j + 1] * w


@numba.njit(cache=True)
def _vehicle_step(Av, B0v, B1v, z, fv_prev, fv_new, zn):  # type: ignore[no-untyped-def]
    """zn = Av z + B0v fv_prev + B1v fv_new; only the tyre DOFs (2, 3) are loaded."""
    for a in range(12):
        s = 0.0
        for b in range(12):
            s += Av[a, b] * z[b]
        for b in range(2, 4):
            s += B0v[a, b] * fv_prev[b] + B1v[a, b] * fv_new[b]
        zn[a] = s


@numba.njit(cache=True)
def _run_steps(motion, road_args, bridge, truck, state, vbi, out):  # type: ignore[no-untyped-def]
    """Advance the coupled vehicle–bridge system ``n_steps`` steps (the numeric kernel, one loop).

    motion: (step0, n_steps, dt, x_front0, speed); road_args: (x0, spacing, heights);
    bridge: ``BridgeDynamics.kernel_bridge``; truck: ``Pass._truck``; state (updated in place):
    (modal state q (3 × n), modal force of the last step, truck state z (12), truck road force,
    tyre contact forces, flags [bridge loaded, unconverged steps]); vbi: (tolerance, max
    iterations, absolute floor, m); out (filled row by row): sensor accel, sensor disp, axle x,
    contact force, deck deflection under the axles, VBI iterations.
    """
    step0, n_steps, dt, x_front0, speed = motion
    road_x0, road_dx, road_h = road_args
    A, B0, B1, phi_uy, phi_rz, phi_s, d_uy, d_rz, deck_len, h_el = bridge
    Av, B0v, B1v, offsets, kt, w_static = truck
    q, f_prev, z, fv_prev, contact, flags = state
    tol, max_it, atol = vbi
    out_acc, out_disp, out_ax, out_p, out_w, out_it = out
    n = A.shape[2]
    n_s = phi_s.shape[0]
    n_deck = phi_uy.shape[0]
    n_el = n_deck - 1
    qn = np.empty((3, n))
    psi = np.zeros((2, n))
    f_new = np.zeros(n)
    U = np.empty(n_deck)
    dU = np.empty(n_deck)
    zn = np.empty(12)
    fv_new = np.zeros(4)
    on = np.zeros(2, dtype=np.bool_)
    el = np.zeros(2, dtype=np.int64)
    N = np.zeros((2, 4))
    r = np.zeros(2)
    road = np.zeros(2)
    w = np.zeros(2)
    P = np.zeros(2)
    Pn = np.zeros(2)
    for j in range(n_steps):
        t1 = (step0 + j + 1) * dt
        x_front = x_front0 + speed * t1
        any_on = False
        for i in range(2):
            x = x_front + offsets[i]
            out_ax[j, i] = x
            road[i] = road_height_at(road_x0, road_dx, road_h, x)
            on[i] = (x >= 0.0) and (x <= deck_len)
            if on[i]:
                any_on = True
                e = min(int(x / h_el), n_el - 1)
                xi = (x - e * h_el) / h_el
                el[i] = e
                N[i, 0] = 1.0 - 3.0 * xi**2 + 2.0 * xi**3
                N[i, 1] = h_el * (xi - 2.0 * xi**2 + xi**3)
                N[i, 2] = 3.0 * xi**2 - 2.0 * xi**3
                N[i, 3] = h_el * (-(xi**2) + xi**3)
        if any_on:
            flags[0] = 1
        moving = flags[0] == 1

        # Bridge: the part of the step that does not depend on the new contact forces.
        if moving:
            for c in range(3):
                for k in range(n):
                    qn[c, k] = (
                        A[c, 0, k] * q[0, k]
                        + A[c, 1, k] * q[1, k]
                        + A[c, 2, k] * q[2, k]
                        + B0[c, k] * f_prev[k]
                    )
        iters = 0
        if any_on:
            for i in range(2):
                if on[i]:
                    e = el[i]
                    for k in range(n):
                        psi[i, k] = (N[i, 0] * phi_uy[e, k] + N[i, 1] * phi_rz[e, k]
                                     + N[i, 2] * phi_uy[e + 1, k] + N[i, 3] * phi_rz[e + 1, k])  # fmt: skip
                else:
                    for k in range(n):
                        psi[i, k] = 0.0
            # Iteration 0: the tyre forces of the last step, at the new axle positions.
            for i in range(2):
                P[i] = contact[i] if on[i] else 0.0
            for k in range(n):
                f_new[k] = -(P[0] * psi[0, k] + P[1] * psi[1, k])
            for c in range(3):
                for k in range(n):
                    qn[c, k] += B1[c, k] * f_new[k]
            U[:] = np.dot(phi_uy, qn[0])  # BLAS: the one O(n_deck·n) product of a coupled step
            for i in range(2):
                w[i] = np.dot(psi[i], qn[0]) if on[i] else 0.0
            while True:
                iters += 1
                # Truck on the road plus the deck deflection under its tyres.
                for i in range(2):
                    r[i] = road[i] + w[i]
                fv_new[2] = kt[0] * r[0]
                fv_new[3] = kt[1] * r[1]
                _vehicle_step(Av, B0v, B1v, z, fv_prev, fv_new, zn)
                for i in range(2):
                    Pn[i] = (w_static[i] + kt[i] * (r[i] - zn[2 + i])) if on[i] else 0.0
                # Bridge under the updated tyre forces (the step is linear in them).
                dp0 = Pn[0] - P[0]
                dp1 = Pn[1] - P[1]
                for k in range(n):
                    f_new[k] -= dp0 * psi[0, k] + dp1 * psi[1, k]
                for c in range(3):
                    for k in range(n):
                        qn[c, k] -= B1[c, k] * (dp0 * psi[0, k] + dp1 * psi[1, k])
                for m in range(n_deck):
                    dU[m] = 0.0
                for i in range(2):
                    if on[i]:
                        dp = Pn[i] - P[i]
                        e = el[i]
                        for m in range(n_deck):
                            dU[m] -= dp * (N[i, 0] * d_uy[m, e] + N[i, 1] * d_rz[m, e]
                                           + N[i, 2] * d_uy[m, e + 1] + N[i, 3] * d_rz[m, e + 1])  # fmt: skip
                du_max = 0.0
                u_max = 0.0
                for m in range(n_deck):
                    U[m] += dU[m]
                    du_max = max(du_max, abs(dU[m]))
                    u_max = max(u_max, abs(U[m]))
                for i in range(2):
                    P[i] = Pn[i]
                    w[i] = np.dot(psi[i], qn[0]) if on[i] else 0.0
                if du_max <= tol * u_max + atol:
                    break
                if iters >= max_it:
                    flags[1] += 1  # not converged within max_it: counted, reported in meta
                    break
        else:
            # No axle on the deck: the truck rolls on the road alone; the bridge is free.
            fv_new[2] = kt[0] * road[0]
            fv_new[3] = kt[1] * road[1]
            _vehicle_step(Av, B0v, B1v, z, fv_prev, fv_new, zn)
            for k in range(n):
                f_new[k] = 0.0
        # Commit the step.
        for a in range(12):
            z[a] = zn[a]
        fv_prev[2] = fv_new[2]
        fv_prev[3] = fv_new[3]
        for i in range(2):
            surface = road[i] + (w[i] if on[i] else 0.0)
            contact[i] = w_static[i] + kt[i] * (surface - z[2 + i])
            out_p[j, i] = contact[i]
            out_w[j, i] = w[i] if on[i] else 0.0
        out_it[j] = iters
        if moving:
            for k in range(n):
                # Flush decayed modes to zero: subnormal arithmetic is ~100x slower, and values this
                # small are 1e-140 below anything the sensors see, far below round-off.
                if abs(qn[0, k]) + abs(qn[1, k]) + abs(qn[2, k]) < TINY:
                    qn[0, k] = 0.0
                    qn[1, k] = 0.0
                    qn[2, k] = 0.0
                q[0, k] = qn[0, k]
                q[1, k] = qn[1, k]
                q[2, k] = qn[2, k]
                f_prev[k] = f_new[k]
            out_acc[j] = np.dot(phi_s, q[2])
            out_disp[j] = np.dot(phi_s, q[0])
        else:
            for s_i in range(n_s):
                out_acc[j, s_i] = 0.0
                out_disp[j, s_i] = 0.0
