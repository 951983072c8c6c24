"""A stream of vehicles over the bridge, every one on the deck coupled to it in the same step.

The bridge is the pass's (``vbi.bridge_dynamics``: every mode, Wilson-θ per mode); the vehicles are
the fleet's (``fleet.VehicleModel``), each with its own speed, entering the simulation ``approach_m``
before the deck at rest on the road (its transient has died out by the deck) and leaving it when its
last axle leaves the deck (it no longer touches the bridge). Within a step the VBI iterates every
contact force together: each vehicle with an axle on the deck is advanced on the road plus the deck
deflection under its tyres, all their tyre forces are applied to the deck, and the two are iterated
until the largest change of deck displacement is below ``vbi_tolerance`` of the largest (as a pass).

``coupled=False`` gives moving forces: each vehicle rides the road alone and its tyre forces load the
bridge, which does not push back, so the bridge's response is linear in the vehicles (the sum of
each one's alone: the superposition check).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from bridge_model.config import BridgeConfig, ScourState
from scour_sim_node.config import ConfigError, SimulationConfig
from scour_sim_node.fleet import VehicleModel
from scour_sim_node.integrate import DirectStepper, Scheme
from scour_sim_node.road import RoadProfile
from scour_sim_node.vbi import ABS_TOL_M, TINY, BridgeDynamics, bridge_dynamics, road_height_at

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ScourChange:
    """From ``at_s`` on the bridge has this scour: taken in at the first instant at or after it
    when no vehicle is on the deck (scour grows over hours; the state maps exactly then, as the
    deck carries no load), the bridge's displacement and velocity carried into the new modes."""

    at_s: float
    scour: ScourState


@dataclass(frozen=True)
class StreamVehicle:
    """One vehicle of the stream: its model, speed and the time its front axle reaches the deck."""

    model: VehicleModel
    speed_m_per_s: float
    enters_s: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed_m_per_s) and 0.25 <= self.speed_m_per_s <= 60.0):
            raise ConfigError(f"speed_m_per_s = {self.speed_m_per_s}: must be in [0.25, 60] m/s")
        if not (math.isfinite(self.enters_s) and self.enters_s >= 0):
            raise ConfigError(f"enters_s = {self.enters_s}: must be ≥ 0 (a vehicle starts off the deck)")

    def leaves_s(self, deck_length_m: float) -> float:
        """The time its last axle leaves the deck, s."""
        return self.enters_s + (deck_length_m + self.model.length_m) / self.speed_m_per_s


@dataclass
class StreamBlock:
    """Samples ``start`` … of the stream (sample k at t = k·dt)."""

    start: int
    t: Array
    accel: Array
    """Sensor horizontal accelerations, m/s² (samples × sensors)."""
    disp: Array
    axles_on_deck: NDArray[np.int32]
    vbi_iterations: NDArray[np.int32]


class Stream:
    """Vehicles over one scour state for ``duration_s``: ``blocks(n)`` streams it, ``run()`` whole."""

    def __init__(
        self,
        vehicles: list[StreamVehicle],
        duration_s: float,
        road: RoadProfile,
        bridge: BridgeConfig | None = None,
        scour: ScourState | None = None,
        sim: SimulationConfig | None = None,
        coupled: bool = True,
        scour_schedule: tuple[ScourChange, ...] = (),
    ) -> None:
        self.bridge_config = bridge or BridgeConfig()
        self.sim = sim or SimulationConfig()
        scour = scour or ScourState()
        scour.validate_for(self.bridge_config)
        if not (math.isfinite(duration_s) and duration_s > 0):
            raise ConfigError(f"duration_s = {duration_s}: must be positive")
        self.dyn: BridgeDynamics = bridge_dynamics(self.bridge_config, scour, self.sim)
        for c in scour_schedule:
            c.scour.validate_for(self.bridge_config)
        self.coupled = coupled
        self.road = road
        self.vehicles = sorted(vehicles, key=lambda v: v.enters_s - self.sim.approach_m / v.speed_m_per_s)
        dt = self.sim.dt
        self.n_samples = math.floor(duration_s / dt + 1e-9) + 1
        L = self.dyn.deck_length_m
        scheme = Scheme.make(self.sim.integrator, dt, self.sim.theta)

        n_v = len(self.vehicles)
        ndof = np.array([v.model.n_dof for v in self.vehicles], dtype=np.int64)
        nax = np.array([v.model.n_axles for v in self.vehicles], dtype=np.int64)
        self._doff = np.concatenate([[0], np.cumsum(ndof)]).astype(np.int64)
        self._aoff = np.concatenate([[0], np.cumsum(nax)]).astype(np.int64)
        self._opoff = np.concatenate([[0], np.cumsum(9 * ndof * ndof)]).astype(np.int64)
        Av = np.zeros(int(self._opoff[-1]))
        B0v = np.zeros_like(Av)
        B1v = np.zeros_like(Av)
        z = np.zeros(3 * int(self._doff[-1]))
        fv = np.zeros(int(self._doff[-1]))
        n_ax = int(self._aoff[-1])
        offsets, tyre, kt, w_static, contact = (np.zeros(n_ax), np.zeros(n_ax, np.int64),
                                                np.zeros(n_ax), np.zeros(n_ax), np.zeros(n_ax))  # fmt: skip
        start_step = np.zeros(n_v, dtype=np.int64)
        x_at_zero = np.zeros(n_v)
        speed = np.zeros(n_v)
        for k, v in enumerate(self.vehicles):
            m = v.model
            A, B0, B1 = DirectStepper(m.M, m.C, m.K, scheme).operator()  # (u, v, a) stacked: 3n × 3n, 3n × n
            n = m.n_dof
            o = self._opoff[k]
            Av[o : o + 9 * n * n] = A.ravel()
            B0v[o : o + 3 * n * n] = B0.ravel()
            B1v[o : o + 3 * n * n] = B1.ravel()
            speed[k] = v.speed_m_per_s
            x_at_zero[k] = -v.speed_m_per_s * v.enters_s  # front axle at t = 0
            t_start = max(0.0, v.enters_s - self.sim.approach_m / v.speed_m_per_s)
            start_step[k] = math.ceil(t_start / dt - 1e-9)
            x0 = x_at_zero[k] + v.speed_m_per_s * start_step[k] * dt + m.axle_offsets_m
            r0 = road.height(x0)
            # At rest, in equilibrium on the road.
            z0: Array = np.asarray(np.linalg.solve(m.K, m.road_force(r0)), dtype=np.float64)
            d = self._doff[k]
            z[3 * d : 3 * d + n] = z0  # state layout per vehicle: (u, v, a), each n long
            fv[d : d + n] = m.road_force(r0)
            a = slice(self._aoff[k], self._aoff[k + 1])
            offsets[a], tyre[a], kt[a] = m.axle_offsets_m, m.tyre_dof, m.tyre_stiffness
            w_static[a] = m.static_axle_loads
            contact[a] = m.contact_forces(z0, r0)
        end_step = np.array([math.floor((v.leaves_s(L)) / dt) + 1 for v in self.vehicles], dtype=np.int64)
        self._vehicles = (self._doff, self._aoff, self._opoff, Av, B0v, B1v, start_step, end_step,
                          x_at_zero, speed, offsets, tyre, kt, w_static)  # fmt: skip
        self._state = (z, fv, contact)
        self._road = (road.x0_m, road.spacing_m, road.heights_m)
        self._vbi = (self.sim.vbi_tolerance, self.sim.vbi_max_iterations, ABS_TOL_M, 1 if coupled else 0)
        self.max_axles = max(1, int(nax.sum()))
        self.unconverged_steps = 0
        self.changes = self._change_steps(scour_schedule)
        """(step the change is taken in, its request) in order, within the stream."""

    def _change_steps(self, schedule: tuple[ScourChange, ...]) -> list[tuple[int, ScourChange]]:
        dt = self.sim.dt
        L = self.dyn.deck_length_m
        busy = sorted((v.enters_s - dt, v.leaves_s(L) + dt) for v in self.vehicles)
        out = []
        for c in sorted(schedule, key=lambda c: c.at_s):
            t = c.at_s
            for a, b in busy:  # the first instant at or after at_s outside every vehicle's crossing
                if a <= t <= b:
                    t = b
            step = max(1, math.ceil(t / dt - 1e-9))
            if step < self.n_samples - 1:
                out.append((step, c))
        return out

    def scour_truth(self) -> list[dict[str, Any]]:
        """Each scour change: when it was asked for and when the bridge took it in, s."""
        return [
            {"at_s": c.at_s, "effective_s": step * self.sim.dt, "scour_m": c.scour.as_dict()}
            for step, c in self.changes
        ]

    def truth(self) -> list[dict[str, float | str]]:
        """Every vehicle's type, speed and the times its front axle enters and its last leaves the deck."""
        L = self.dyn.deck_length_m
        return [
            {
                "vehicle": v.model.name,
                "speed_m_per_s": v.speed_m_per_s,
                "enters_s": v.enters_s,
                "leaves_s": v.leaves_s(L),
            }
            for v in self.vehicles
        ]

    def blocks(self, block_size: int = 1 << 15) -> Iterator[StreamBlock]:
        """The stream in blocks of ``block_size`` samples (sample 0: the bridge at rest)."""
        if block_size < 1:
            raise ValueError(f"block_size = {block_size}: must be ≥ 1")
        d = self.dyn
        n = d.omega.size
        n_s = d.phi_sensor.shape[0]
        q = np.zeros((3, n))
        f_prev = np.zeros(n)
        z, fv, contact = (x.copy() for x in self._state)
        flags = np.zeros(4, dtype=np.int64)  # [bridge loaded, unconverged, next vehicle, first active]
        active = np.zeros(len(self.vehicles), dtype=np.bool_)
        yield StreamBlock(0, np.zeros(1), np.zeros((1, n_s)), np.zeros((1, n_s)),
                          np.zeros(1, np.int32), np.zeros(1, np.int32))  # fmt: skip
        step = 0
        total = self.n_samples - 1
        changes = list(self.changes)
        while step < total:
            if changes and changes[0][0] == step:
                d = self._take_in(d, changes.pop(0)[1].scour, q, f_prev)
            m = min(block_size, total - step, *(c[0] - step for c in changes[:1]))
            acc, dsp = np.empty((m, n_s)), np.empty((m, n_s))
            on, it = np.empty(m, np.int32), np.empty(m, np.int32)
            _stream_steps(
                (step, m, self.sim.dt),
                self._road,
                d.kernel_bridge,
                self._vehicles,
                (q, f_prev, z, fv, contact, flags, active),
                self._vbi,
                self.max_axles,
                (acc, dsp, on, it),
            )
            t = (step + 1 + np.arange(m, dtype=np.float64)) * self.sim.dt
            self.unconverged_steps = int(flags[1])
            yield StreamBlock(step + 1, t, acc, dsp, on, it)
            step += m

    def _take_in(self, old: BridgeDynamics, scour: ScourState, q: Array, f_prev: Array) -> BridgeDynamics:
        """The bridge's state (q, in place) carried into the modes of a new scour state: the
        physical displacement, velocity and acceleration kept (mass-normalised modes: q = φᵀ M u;
        Wilson-θ's acceleration is its own state, not the equation of motion's at the step's end,
        so it is carried too). The deck is empty: no force is carried."""
        new = bridge_dynamics(self.bridge_config, scour, self.sim)
        if new.phi.shape != old.phi.shape:
            raise ValueError("a scour change that changes the model's DOFs cannot be carried over")
        mass = new.model.M
        for c in range(3):
            q[c] = new.phi.T @ (mass @ (old.phi @ q[c]))
        f_prev[:] = 0.0
        return new

    def run(self, block_size: int = 1 << 15) -> StreamBlock:
        blocks = list(self.blocks(block_size))
        return StreamBlock(
            0,
            np.concatenate([b.t for b in blocks]),
            np.concatenate([b.accel for b in blocks]),
            np.concatenate([b.disp for b in blocks]),
            np.concatenate([b.axles_on_deck for b in blocks]),
            np.concatenate([b.vbi_iterations for b in blocks]),
        )


@numba.njit(cache=True)
def _vehicle_advance(k, doff, opoff, Av, B0v, B1v, z, fv_prev, fv_new, zn):  # type: ignore[no-untyped-def]
    """zn = A z + B0 fv_prev + B1 fv_new for vehicle k (its slice of the flat arrays)."""
    d = doff[k]
    n = doff[k + 1] - d
    o = opoff[k]
    s3 = 3 * n
    for a in range(s3):
        s = 0.0
        row = o + a * s3
        for b in range(s3):
            s += Av[row + b] * z[3 * d + b]
        rowb = o + a * n
        for b in range(n):
            s += B0v[rowb + b] * fv_prev[d + b] + B1v[rowb + b] * fv_new[d + b]
        zn[3 * d + a] = s


@numba.njit(cache=True)
def _stream_steps(motion, road_args, bridge, vehicles, state, vbi, max_axles, out):  # type: ignore[no-untyped-def]
    """Advance bridge and vehicles ``n_steps`` steps (the stream's kernel; see ``vbi._run_steps``,
    of which this is the many-vehicle form)."""
    step0, n_steps, dt = motion
    road_x0, road_dx, road_h = road_args
    A, B0, B1, phi_uy, phi_rz, phi_s, d_uy, d_rz, deck_len, h_el = bridge
    (doff, aoff, opoff, Av, B0v, B1v, start_step, end_step, x_at_zero, speed, offsets, tyre, kt,
     w_static) = vehicles  # fmt: skip
    q, f_prev, z, fv_prev, contact, flags, active = state
    tol, max_it, atol, coupled = vbi
    out_acc, out_disp, out_on, out_it = out
    n = A.shape[2]
    n_deck = phi_uy.shape[0]
    n_el = n_deck - 1
    n_v = start_step.size
    qn = np.empty((3, n))
    f_new = np.zeros(n)
    U = np.empty(n_deck)
    dU = np.empty(n_deck)
    zn = np.empty(z.size)
    fv_new = np.zeros(fv_prev.size)
    # The axles on the deck this step: global axle index, element, shape functions, modal row.
    ax = np.zeros(max_axles, dtype=np.int64)
    el = np.zeros(max_axles, dtype=np.int64)
    N = np.zeros((max_axles, 4))
    psi = np.zeros((max_axles, n))
    P = np.zeros(max_axles)
    Pn = np.zeros(max_axles)
    w = np.zeros(max_axles)
    road = np.zeros(offsets.size)
    on_deck = np.zeros(offsets.size, dtype=np.bool_)
    veh_on = np.zeros(n_v, dtype=np.bool_)
    for j in range(n_steps):
        s1 = step0 + j + 1
        t1 = s1 * dt
        # Vehicles whose first state is this step's start join; those gone off the deck leave.
        while flags[2] < n_v and start_step[flags[2]] <= s1 - 1:
            active[flags[2]] = True
            flags[2] += 1
        while flags[3] < flags[2] and not active[flags[3]]:
            flags[3] += 1  # every vehicle before it has left: the loops below start here
        lo = flags[3]
        n_on = 0
        for k in range(lo, flags[2]):
            if not active[k]:
                continue
            veh_on[k] = False
            xf = x_at_zero[k] + speed[k] * t1
            for a in range(aoff[k], aoff[k + 1]):
                x = xf + offsets[a]
                road[a] = road_height_at(road_x0, road_dx, road_h, x)
                on_deck[a] = (x >= 0.0) and (x <= deck_len)
                if on_deck[a]:
                    veh_on[k] = True
                    e = min(int(x / h_el), n_el - 1)
                    xi = (x - e * h_el) / h_el
                    ax[n_on] = a
                    el[n_on] = e
                    N[n_on, 0] = 1.0 - 3.0 * xi**2 + 2.0 * xi**3
                    N[n_on, 1] = h_el * (xi - 2.0 * xi**2 + xi**3)
                    N[n_on, 2] = 3.0 * xi**2 - 2.0 * xi**3
                    N[n_on, 3] = h_el * (-(xi**2) + xi**3)
                    n_on += 1
        if n_on > 0:
            flags[0] = 1
        moving = flags[0] == 1
        if moving:
            for c in range(3):
                for m in range(n):
                    qn[c, m] = (A[c, 0, m] * q[0, m] + A[c, 1, m] * q[1, m] + A[c, 2, m] * q[2, m]
                                + B0[c, m] * f_prev[m])  # fmt: skip
        for i in range(n_on):
            e = el[i]
            for m in range(n):
                psi[i, m] = (N[i, 0] * phi_uy[e, m] + N[i, 1] * phi_rz[e, m]
                             + N[i, 2] * phi_uy[e + 1, m] + N[i, 3] * phi_rz[e + 1, m])  # fmt: skip
        # Vehicles off the deck (and every vehicle for moving forces) ride the road alone: one step.
        for k in range(lo, flags[2]):
            if not active[k] or (coupled == 1 and veh_on[k]):
                continue
            for b in range(doff[k], doff[k + 1]):
                fv_new[b] = 0.0
            for a in range(aoff[k], aoff[k + 1]):
                fv_new[doff[k] + tyre[a]] += kt[a] * road[a]
            _vehicle_advance(k, doff, opoff, Av, B0v, B1v, z, fv_prev, fv_new, zn)
        iters = 0
        for m in range(n):
            f_new[m] = 0.0
        if n_on > 0 and coupled == 0:
            for i in range(n_on):
                a = ax[i]
                k = _owner(aoff, a)
                P[i] = w_static[a] + kt[a] * (road[a] - zn[3 * doff[k] + tyre[a]])
                for m in range(n):
                    f_new[m] -= P[i] * psi[i, m]
            for c in range(3):
                for m in range(n):
                    qn[c, m] += B1[c, m] * f_new[m]
        elif n_on > 0:
            # Iteration 0: the tyre forces of the last step, at the new axle positions.
            for i in range(n_on):
                P[i] = contact[ax[i]]
                for m in range(n):
                    f_new[m] -= P[i] * psi[i, m]
            for c in range(3):
                for m in range(n):
                    qn[c, m] += B1[c, m] * f_new[m]
            U[:] = np.dot(phi_uy, qn[0])
            for i in range(n_on):
                w[i] = np.dot(psi[i], qn[0])
            while True:
                iters += 1
                # Every vehicle on the deck on the road plus the deck deflection under its tyres.
                for k in range(lo, flags[2]):
                    if active[k] and veh_on[k]:
                        for b in range(doff[k], doff[k + 1]):
                            fv_new[b] = 0.0
                        for a in range(aoff[k], aoff[k + 1]):
                            fv_new[doff[k] + tyre[a]] += kt[a] * road[a]
                for i in range(n_on):
                    a = ax[i]
                    k = _owner(aoff, a)
                    fv_new[doff[k] + tyre[a]] += kt[a] * w[i]
                for k in range(lo, flags[2]):
                    if active[k] and veh_on[k]:
                        _vehicle_advance(k, doff, opoff, Av, B0v, B1v, z, fv_prev, fv_new, zn)
                for i in range(n_on):
                    a = ax[i]
                    k = _owner(aoff, a)
                    Pn[i] = w_static[a] + kt[a] * (road[a] + w[i] - zn[3 * doff[k] + tyre[a]])
                # The bridge under the updated tyre forces (the step is linear in them).
                for m in range(n_deck):
                    dU[m] = 0.0
                for i in range(n_on):
                    dp = Pn[i] - P[i]
                    for m in range(n):
                        f_new[m] -= dp * psi[i, m]
                        for c in range(3):
                            qn[c, m] -= B1[c, m] * dp * psi[i, m]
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
                for i in range(n_on):
                    P[i] = Pn[i]
                    w[i] = np.dot(psi[i], qn[0])
                if du_max <= tol * u_max + atol:
                    break
                if iters >= max_it:
                    flags[1] += 1
                    break
        # Commit the step.
        for k in range(lo, flags[2]):
            if not active[k]:
                continue
            for b in range(3 * doff[k], 3 * doff[k + 1]):
                z[b] = zn[b]
            for b in range(doff[k], doff[k + 1]):
                fv_prev[b] = fv_new[b]
            for a in range(aoff[k], aoff[k + 1]):
                contact[a] = w_static[a] + kt[a] * (road[a] - z[3 * doff[k] + tyre[a]])
        if coupled == 1:
            for i in range(n_on):
                a = ax[i]
                contact[a] += kt[a] * w[i]
        for k in range(lo, flags[2]):
            if active[k] and s1 >= end_step[k]:
                active[k] = False
        out_on[j] = n_on
        out_it[j] = iters
        if moving:
            for m in range(n):
                if abs(qn[0, m]) + abs(qn[1, m]) + abs(qn[2, m]) < TINY:
                    qn[0, m] = 0.0
                    qn[1, m] = 0.0
                    qn[2, m] = 0.0
                q[0, m] = qn[0, m]
                q[1, m] = qn[1, m]
                q[2, m] = qn[2, m]
                f_prev[m] = f_new[m]
            out_acc[j] = np.dot(phi_s, q[2])
            out_disp[j] = np.dot(phi_s, q[0])
        else:
            for c in range(phi_s.shape[0]):
                out_acc[j, c] = 0.0
                out_disp[j, c] = 0.0


@numba.njit(cache=True)
def _owner(aoff, a):  # type: ignore[no-untyped-def]
    """The vehicle that axle ``a`` belongs to (binary search of the axle offsets)."""
    lo, hi = 0, aoff.size - 2
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if aoff[mid] <= a:
            lo = mid
        else:
            hi = mid - 1
    return lo
