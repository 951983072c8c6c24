"""Implicit time integration of M ü + C u̇ + K u = F: Wilson-θ (default θ = 1.4) and Newmark
average acceleration (the cross-check).

A step of either scheme is linear in (u, v, a) and the loads, so it can be written as

    s_{n+1} = A · s_n + B0 · F_n + B1 · F_{n+1},    s = (u, v, a).

:class:`DirectStepper` takes steps on the physical matrices with K̂ factorised once.
:func:`modal_operator` gives A, B0, B1 per mode for a classically damped system in its modal
coordinates (m = 1, c = 2ζω, k = ω²): with *all* modes kept this is the same scheme as the direct
one, to round-off, because the mass-normalised modes diagonalise M, C = αM + βK and K̂ at once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Scheme:
    """Integration constants of one scheme at one step size (Bathe's notation for Wilson-θ)."""

    name: str
    dt: float
    theta: float = 1.4

    @classmethod
    def make(cls, name: str, dt: float, theta: float = 1.4) -> Scheme:
        if name not in ("wilson", "newmark"):
            raise ValueError(f"unknown integrator {name!r}: choose wilson or newmark")
        if not dt > 0:
            raise ValueError(f"dt = {dt}: must be positive")
        return cls(name, dt, theta if name == "wilson" else 1.0)

    @property
    def mass_coefficient(self) -> float:
        """K̂ = K + c_m·M + c_c·C: the coefficient c_m."""
        if self.name == "wilson":
            return 6.0 / (self.theta * self.dt) ** 2
        return 4.0 / self.dt**2

    @property
    def damping_coefficient(self) -> float:
        if self.name == "wilson":
            return 3.0 / (self.theta * self.dt)
        return 2.0 / self.dt


MatVec = Callable[[Array], Array]


def _step(
    scheme: Scheme,
    solve: MatVec,
    mul_m: MatVec,
    mul_c: MatVec,
    u: Array,
    v: Array,
    a: Array,
    f0: Array,
    f1: Array,
) -> tuple[Array, Array, Array]:
    """One step of the scheme; ``solve`` applies K̂⁻¹, ``mul_m``/``mul_c`` apply M and C."""
    dt = scheme.dt
    if scheme.name == "wilson":
        th = scheme.theta
        tau = th * dt
        a0, a1 = 6.0 / tau**2, 3.0 / tau
        a2, a3 = 2.0 * a1, tau / 2.0
        rhs = (1.0 - th) * f0 + th * f1 + mul_m(a0 * u + a2 * v + 2.0 * a) + mul_c(a1 * u + 2.0 * v + a3 * a)
        u_tau = solve(rhs)
        a_new = (a0 / th) * (u_tau - u) - (a2 / th) * v + (1.0 - 3.0 / th) * a
        v_new = v + 0.5 * dt * (a_new + a)
        u_new = u + dt * v + (dt**2 / 6.0) * (a_new + 2.0 * a)
        return u_new, v_new, a_new
    # Newmark, γ = 1/2, β = 1/4 (average acceleration).
    c0, c1 = 4.0 / dt**2, 4.0 / dt
    rhs = f1 + mul_m(c0 * u + c1 * v + a) + mul_c((2.0 / dt) * u + v)
    u_new = solve(rhs)
    a_new = c0 * (u_new - u) - c1 * v - a
    v_new = v + 0.5 * dt * (a + a_new)
    return u_new, v_new, a_new


class DirectStepper:
    """Time stepping on the physical (dense or sparse) matrices; K̂ is factorised once here."""

    def __init__(self, M, C, K, scheme: Scheme) -> None:  # type: ignore[no-untyped-def]
        self.scheme = scheme
        self.M, self.C, self.K = M, C, K
        khat = K + scheme.mass_coefficient * M + scheme.damping_coefficient * C
        if sp.issparse(khat):
            lu = spla.splu(sp.csc_matrix(khat))
            self._solve: MatVec = lu.solve
        else:
            factor = scipy.linalg.cho_factor(np.asarray(khat))
            self._solve = lambda b: scipy.linalg.cho_solve(factor, b)

    def initial_acceleration(self, u: Array, v: Array, f: Array) -> Array:
        """a₀ from the equation of motion at t = 0."""
        rhs = f - self.K @ u - self.C @ v
        if sp.issparse(self.M):
            return np.asarray(spla.spsolve(sp.csc_matrix(self.M), rhs))
        return np.linalg.solve(self.M, rhs)

    def step(self, u: Array, v: Array, a: Array, f0: Array, f1: Array) -> tuple[Array, Array, Array]:
        return _step(self.scheme, self._solve, self.M.__matmul__, self.C.__matmul__, u, v, a, f0, f1)

    def operator(self) -> tuple[Array, Array, Array]:
        """Dense (A, B0, B1) of the step for a small system: A is 3m×3m, B0 and B1 are 3m×m."""
        m = self.K.shape[0]
        eye = np.eye(m)
        zero = np.zeros((m, m))
        cols_a = []
        for block in range(3):
            s = [zero, zero, zero]
            s[block] = eye
            cols_a.append(np.vstack(self.step(s[0], s[1], s[2], zero, zero)))
        A = np.hstack(cols_a)
        B0 = np.vstack(self.step(zero, zero, zero, eye, zero))
        B1 = np.vstack(self.step(zero, zero, zero, zero, eye))
        return A, B0, B1


def modal_operator(omega: Array, zeta: Array, scheme: Scheme) -> tuple[Array, Array, Array]:
    """Per-mode step operator for q̈ + 2ζω q̇ + ω² q = f: A (n,3,3), B0 (n,3), B1 (n,3)."""
    omega = np.asarray(omega, dtype=float)
    c = 2.0 * np.asarray(zeta, dtype=float) * omega
    k = omega**2
    khat = k + scheme.mass_coefficient + scheme.damping_coefficient * c

    def solve(b: Array) -> Array:
        return b / khat

    def mul_m(x: Array) -> Array:
        return x

    def mul_c(x: Array) -> Array:
        return c * x

    n = omega.size
    one, zero = np.ones(n), np.zeros(n)
    A = np.empty((n, 3, 3))
    for j in range(3):
        s = [zero, zero, zero]
        s[j] = one
        A[:, :, j] = np.stack(_step(scheme, solve, mul_m, mul_c, s[0], s[1], s[2], zero, zero), axis=1)
    B0 = np.stack(_step(scheme, solve, mul_m, mul_c, zero, zero, zero, one, zero), axis=1)
    B1 = np.stack(_step(scheme, solve, mul_m, mul_c, zero, zero, zero, zero, one), axis=1)
    return A, B0, B1


def sdof_period_ratio(omega: float, zeta: float, scheme: Scheme) -> float:
    """Numerical / exact damped frequency of the scheme for one mode (the period error of SPEC §3)."""
    A, _, _ = modal_operator(np.array([omega]), np.array([zeta]), scheme)
    lam = np.linalg.eigvals(A[0])
    principal = lam[np.argmax(np.abs(np.angle(lam)) * (np.abs(lam) > 1e-3))]
    numerical = abs(np.angle(principal)) / scheme.dt
    return float(numerical / (omega * np.sqrt(1.0 - zeta**2)))
