"""Free vibration in closed form, in modal coordinates: what a campaign of thousands of windows
needs instead of time stepping.

With Rayleigh damping C = αM + βK the modes decouple exactly, so a free decay from a physical
state (u₀, v₀) is, mode by mode, q_k(t) = e^{−ζω t}(q₀ cos ω_d t + (q̇₀ + ζω q₀)/ω_d · sin ω_d t)
with q₀ = φ_kᵀ M u₀, q̇₀ = φ_kᵀ M v₀ — exact, not an integration (the graph's Wilson-θ stepping
lengthens a 16 Hz period by ≈ 0.01 % at 1 kHz; this has no such error). Modes above ``f_max_hz``
are left out: every identification low-passes below 100 Hz before it looks.

The free vibration starts from where a truck leaves the bridge: ``departure_states`` runs real
VBI passes (random speeds, roads, masses) to the moment the rear axle leaves and keeps the
bridge's physical state; a campaign window draws one and lets the bridge of that day ring from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from bridge_model.config import DEFAULT_SENSORS, BridgeConfig, ScourState, SensorSpec
from bridge_model.fem.bridge import UX, assemble, frame_stiffness
from bridge_model.fem.modes import rayleigh_coefficients, rayleigh_damping_ratio

Array = NDArray[np.float64]
F_MAX_HZ = 150.0
E_RATIO_RESOLVE = 0.004
"""Beyond this change of E since a basis was solved, solve again rather than perturb."""
N_EIG = 48
"""Modes asked of the sparse solver (44 lie below 150 Hz on the design bridge; a stiffened one has fewer)."""


@dataclass(frozen=True)
class ModalBasis:
    """The modes of one bridge state below ``F_MAX_HZ``, ready for closed-form free decay."""

    omega: Array
    """rad/s, ascending."""
    zeta: Array
    phi_sensor: Array
    """Sensor horizontal displacement per unit modal coordinate (sensors × modes)."""
    phi_M: Array
    """φᵀM (modes × active DOFs): projects a physical state onto the modes."""
    frame_share: Array
    """κ_k = φ_kᵀ K_frame φ_k / ω_k²: the share of each mode's stiffness in the frame (members),
    the rest in the springs. Scaling every member's E by r moves ω_k² to ω_k²(1 + κ_k (r − 1))
    to first order (``with_e_ratio``)."""
    damping_ratio: float

    def with_e_ratio(self, r: float) -> ModalBasis:
        """This state with every member's E × r, by first-order perturbation of the eigenvalues
        (shapes kept): K_frame scales exactly by r, so the error is second order — ≤ 1.3e-5 in
        frequency at r − 1 = ±1 %, ≤ 4e-6 at ±0.5 % over the 20 lowest modes (test); a campaign
        re-solves beyond ±0.4 % (``E_RATIO_RESOLVE``)."""
        w = self.omega * np.sqrt(1.0 + self.frame_share * (r - 1.0))
        alpha, beta = rayleigh_coefficients(w[0], w[1], self.damping_ratio)
        return ModalBasis(
            w,
            rayleigh_damping_ratio(w, alpha, beta),
            self.phi_sensor,
            self.phi_M,
            self.frame_share,
            self.damping_ratio,
        )


def modal_basis(
    config: BridgeConfig,
    scour: ScourState | None = None,
    sensors: tuple[SensorSpec, ...] = DEFAULT_SENSORS,
    f_max_hz: float = F_MAX_HZ,
) -> ModalBasis:
    """Lowest modes (sparse shift-invert, one BLAS thread: the same state gives the same basis
    whatever process computes it) and the Rayleigh damping of this state's own modes 1 and 2,
    as the VBI model imposes it."""
    model = assemble(config, scour)
    with threadpool_limits(1):
        k = min(N_EIG, model.dof_active - 2)
        start = np.ones(model.dof_active)  # fixed: ARPACK's default start is random
        w2, phi = scipy.sparse.linalg.eigsh(model.K.tocsc(), k=k, M=model.M.tocsc(), sigma=0.0, v0=start)
    order = np.argsort(w2)
    w2, phi = w2[order], phi[:, order]
    if w2[0] <= 0:
        raise ValueError(f"the model is a mechanism (lowest eigenvalue {w2[0]:.3g})")
    omega = np.sqrt(w2)
    if omega[-1] < 2 * math.pi * f_max_hz:
        raise ValueError(f"{k} modes reach only {omega[-1] / 2 / math.pi:.0f} Hz < f_max {f_max_hz:g} Hz")
    alpha, beta = rayleigh_coefficients(omega[0], omega[1], config.damping_ratio)
    keep = omega <= 2 * math.pi * f_max_hz
    omega, phi = omega[keep], phi[:, keep]
    zeta = rayleigh_damping_ratio(omega, alpha, beta)
    k_frame = frame_stiffness(config)[np.ix_(model.active, model.active)]
    share = np.einsum("ik,ik->k", phi, k_frame @ phi) / omega**2
    nodes = [model.mesh.sensor_node(config, s) for s in sensors]
    ux = np.array([model.dof(n, UX) for n in nodes])
    phi_M = np.ascontiguousarray((model.M @ phi).T)
    return ModalBasis(omega, zeta, np.ascontiguousarray(phi[ux]), phi_M, share, config.damping_ratio)


def decay_poles(
    basis: ModalBasis, u0: Array, v0: Array
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """Each mode's pole s_k and complex modal acceleration C_k s_k² of the free decay from
    (u₀, v₀): q_k(t) = Re(C_k e^{s_k t}) with C_k = q₀ − i (q̇₀ + ζω q₀)/ω_d, so
    q̈_k(t) = Re(C_k s_k² e^{s_k t}) and |C_k s_k²| is the mode's acceleration amplitude."""
    q0 = basis.phi_M @ u0
    qd0 = basis.phi_M @ v0
    w, z = basis.omega, basis.zeta
    wd = w * np.sqrt(1.0 - z**2)
    sk = -z * w + 1j * wd
    ck = q0 - 1j * (qd0 + z * w * q0) / wd
    return sk, ck * sk**2


def free_decay(basis: ModalBasis, u0: Array, v0: Array, n_samples: int, fs_hz: float) -> Array:
    """Sensor accelerations (n_samples × sensors, m/s²) of the free decay from (u₀, v₀), sample 0
    at the start; exact for the basis's modes."""
    sk, acc = decay_poles(basis, u0, v0)
    weights = acc[:, None] * basis.phi_sensor.T
    # e^{s t} over one block of samples, then block starts by one exponential each (a product
    # per sample instead of a complex exp: 7× faster, equal to rounding)
    block = min(n_samples, 512)
    n_blocks = -(-n_samples // block)
    starts = np.exp(np.arange(n_blocks, dtype=float)[:, None] * (block / fs_hz) * sk[None, :])
    head_modes = np.exp(np.arange(block, dtype=float)[:, None] / fs_hz * sk[None, :])
    out = np.empty((n_blocks * block, weights.shape[1]))
    for j in range(n_blocks):
        out[j * block : (j + 1) * block] = ((head_modes * starts[j]) @ weights).real
    return out[:n_samples]
