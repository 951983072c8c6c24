"""Element matrices: the 6-DOF Euler–Bernoulli frame element (paper Eq. 1a/1b) and its rotation.

Local DOF order per element: (u1, v1, θ1, u2, v2, θ2) — axial, transverse, rotation at each end.
Global DOF order per node: (ux, uy, θ) with x horizontal (along the deck) and y vertical (up).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Matrix = NDArray[np.float64]


def frame_stiffness_local(EA: float, EI: float, L: float) -> Matrix:
    """Eq. (1a): axial bar plus Euler–Bernoulli bending, 6×6, in local axes (N, m)."""
    a = EA / L
    b12, b6, b4, b2 = 12 * EI / L**3, 6 * EI / L**2, 4 * EI / L, 2 * EI / L
    return np.array(
        [
            [a, 0, 0, -a, 0, 0],
            [0, b12, b6, 0, -b12, b6],
            [0, b6, b4, 0, -b6, b2],
            [-a, 0, 0, a, 0, 0],
            [0, -b12, -b6, 0, b12, -b6],
            [0, b6, b2, 0, -b6, b4],
        ],
        dtype=float,
    )


def frame_mass_local(rho_A: float, L: float) -> Matrix:
    """Eq. (1b): consistent mass, 6×6, in local axes (kg, kg·m, kg·m²), axial terms 140/70."""
    m = np.array(
        [
            [140, 0, 0, 70, 0, 0],
            [0, 156, 22 * L, 0, 54, -13 * L],
            [0, 22 * L, 4 * L**2, 0, 13 * L, -3 * L**2],
            [70, 0, 0, 140, 0, 0],
            [0, 54, 13 * L, 0, 156, -22 * L],
            [0, -13 * L, -3 * L**2, 0, -22 * L, 4 * L**2],
        ],
        dtype=float,
    )
    return rho_A * L / 420.0 * m


def rotation(c: float, s: float) -> Matrix:
    """Transformation T with u_local = T · u_global for an element whose axis is (c, s)."""
    r = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    t = np.zeros((6, 6))
    t[:3, :3] = r
    t[3:, 3:] = r
    return t


def frame_global(
    EA: float, EI: float, rho_A: float, xy_i: tuple[float, float], xy_j: tuple[float, float]
) -> tuple[Matrix, Matrix]:
    """Stiffness and consistent mass of a frame element from node i to node j, global axes."""
    dx, dy = xy_j[0] - xy_i[0], xy_j[1] - xy_i[1]
    L = float(np.hypot(dx, dy))
    if L <= 0:
        raise ValueError(f"zero-length element between {xy_i} and {xy_j}")
    t = rotation(dx / L, dy / L)
    k = t.T @ frame_stiffness_local(EA, EI, L) @ t
    m = t.T @ frame_mass_local(rho_A, L) @ t
    return k, m
