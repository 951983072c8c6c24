"""The 4-DOF sprung two-axle truck (paper §2.3, Table 2).

DOFs, measured from static equilibrium, up positive: body bounce y_b, body pitch φ (nose up), front
axle hop y_1, rear axle hop y_2. The front axle sits S1 ahead of the body's centre of mass and the
rear axle S2 behind it, so the suspension attachment points move by y_b + S1·φ and y_b − S2·φ.
Tyres are linear springs with no damping; the tyre force on the deck is P_i = W_i + K_t,i (r_i − y_i),
where r_i is the height of the surface under axle i (road profile plus deck deflection).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from scour_sim_node.config import VehicleConfig

G = 9.81
"""Gravitational acceleration, m/s²."""

DOF_NAMES: tuple[str, ...] = ("body_bounce", "body_pitch", "front_axle_hop", "rear_axle_hop")


@dataclass(frozen=True)
class Vehicle:
    config: VehicleConfig
    M: NDArray[np.float64]
    C: NDArray[np.float64]
    K: NDArray[np.float64]
    tyre_stiffness: NDArray[np.float64]
    """(K_t1, K_t2), N/m."""
    static_axle_loads: NDArray[np.float64]
    """(W_1, W_2): weight carried by the front and rear tyres at rest, N."""
    axle_offsets: NDArray[np.float64]
    """Axle positions relative to the front axle, m: (0, −wheelbase)."""

    @classmethod
    def from_config(cls, c: VehicleConfig) -> Vehicle:
        s1, s2 = c.front_to_cg_m, c.rear_to_cg_m
        M = np.diag([c.body_mass_kg, c.pitch_inertia_kgm2, c.front_axle_mass_kg, c.rear_axle_mass_kg])
        K = _suspension_matrix(c.front_suspension_N_per_m, c.rear_suspension_N_per_m, s1, s2)
        K[2, 2] += c.front_tyre_N_per_m
        K[3, 3] += c.rear_tyre_N_per_m
        C = _suspension_matrix(c.front_damping_Ns_per_m, c.rear_damping_Ns_per_m, s1, s2)
        wheelbase = s1 + s2
        loads = G * np.array(
            [
                c.body_mass_kg * s2 / wheelbase + c.front_axle_mass_kg,
                c.body_mass_kg * s1 / wheelbase + c.rear_axle_mass_kg,
            ]
        )
        return cls(
            config=c,
            M=M,
            C=C,
            K=K,
            tyre_stiffness=np.array([c.front_tyre_N_per_m, c.rear_tyre_N_per_m]),
            static_axle_loads=loads,
            axle_offsets=np.array([0.0, -wheelbase]),
        )

    def eigenfrequencies_hz(self) -> NDArray[np.float64]:
        """Undamped natural frequencies, Hz, ascending (bounce, pitch, front hop, rear hop)."""
        w2 = scipy.linalg.eigh(self.K, self.M, eigvals_only=True)
        return np.sqrt(w2) / (2.0 * math.pi)

    def road_force(self, r: NDArray[np.float64]) -> NDArray[np.float64]:
        """Generalised force on the vehicle DOFs from surface heights r = (r_1, r_2) under the tyres."""
        f = np.zeros(4)
        f[2:] = self.tyre_stiffness * r
        return f

    def contact_forces(self, y_axles: NDArray[np.float64], r: NDArray[np.float64]) -> NDArray[np.float64]:
        """Downward tyre forces on the surface, N: P_i = W_i + K_t,i (r_i − y_i)."""
        return self.static_axle_loads + self.tyre_stiffness * (r - y_axles)


def _suspension_matrix(k1: float, k2: float, s1: float, s2: float) -> NDArray[np.float64]:
    """Stiffness (or damping) of the two suspension units between body and axles."""
    return np.array(
        [
            [k1 + k2, k1 * s1 - k2 * s2, -k1, -k2],
            [k1 * s1 - k2 * s2, k1 * s1**2 + k2 * s2**2, -k1 * s1, k2 * s2],
            [-k1, -k1 * s1, k1, 0.0],
            [-k2, k2 * s2, 0.0, k2],
        ]
    )
