"""Winkler spring stiffnesses from the API sand curves, small-strain (paper §2.2, Eq. 5–10)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from bridge_model.config import Soil


def lateral_stiffness(soil: Soil, depth_m: NDArray[np.float64], spacing_m: float) -> NDArray[np.float64]:
    """Discrete lateral spring k_L,i = k·z·Δz, N/m (Eq. 6–7).

    The initial slope of the hyperbolic p–y curve p = A·p_u·tanh(k·z·y / (A·p_u)) is k·z
    whatever A·p_u is, so the small-strain spring needs only k.
    """
    return soil.k_subgrade * np.asarray(depth_m, dtype=float) * spacing_m


def vertical_stiffness(soil: Soil, depth_m: NDArray[np.float64], spacing_m: float) -> NDArray[np.float64]:
    """Discrete vertical (shaft) spring k_V,i = t_max / z_mob · A_s, N/m (Eq. 8–10).

    t_max = K·p′₀·tan δ with p′₀ = γ′·z (normally consolidated sand); A_s = perimeter · Δz.
    """
    p0 = soil.gamma_eff * np.asarray(depth_m, dtype=float)
    t_max = soil.K_lateral_earth * p0 * math.tan(math.radians(soil.delta_deg))
    shear_area = soil.shaft_perimeter_m * spacing_m
    return t_max / soil.z_mob_m * shear_area
