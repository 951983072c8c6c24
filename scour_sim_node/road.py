"""ISO 8608 random road profiles, seeded and vectorised.

The displacement PSD is Gd(n) = Gd(n0)·(n/n0)^(−w) (one-sided, m³, n in cycles/m). A profile is a
sum of harmonics at n_k = k/L with amplitudes √(2·Gd(n_k)·Δn) and uniform random phases, evaluated
on a regular grid by one inverse FFT, so its expected PSD is exactly Gd at every n_k in the band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from scour_sim_node.config import RoadConfig


@dataclass(frozen=True)
class RoadProfile:
    """Heights on a regular grid; ``height(x)`` interpolates linearly (flat outside the grid)."""

    x0_m: float
    spacing_m: float
    heights_m: NDArray[np.float64]
    road_class: str

    @property
    def x(self) -> NDArray[np.float64]:
        return self.x0_m + self.spacing_m * np.arange(len(self.heights_m), dtype=np.float64)

    def height(self, x: NDArray[np.float64] | float) -> NDArray[np.float64]:
        return np.asarray(np.interp(x, self.x, self.heights_m), dtype=np.float64)


def iso8608_psd(n: NDArray[np.float64], gd_n0: float, n0: float = 0.1, w: float = 2.0) -> NDArray[np.float64]:
    """ISO 8608 displacement PSD Gd(n), m³, at spatial frequencies n (cycles/m)."""
    return gd_n0 * (np.asarray(n, dtype=float) / n0) ** (-w)


def generate_profile(
    road_class: str,
    x_start_m: float,
    x_end_m: float,
    rng: np.random.Generator,
    config: RoadConfig | None = None,
) -> RoadProfile:
    """A random profile of an ISO class covering [x_start_m, x_end_m]; 'smooth' gives zeros."""
    config = config or RoadConfig()
    if not x_end_m > x_start_m:
        raise ValueError(f"road extent [{x_start_m}, {x_end_m}] m is empty")
    dx = config.sample_spacing_m
    gd_n0 = config.gd_n0(road_class)
    # Long enough for the extent and for the longest wavelength kept; a power of two for the FFT.
    needed = max((x_end_m - x_start_m) / dx + 2, 1.0 / (config.n_min_cycles_per_m * dx))
    n_points = 1 << int(np.ceil(np.log2(needed)))
    length = n_points * dx
    n = np.asarray(np.fft.rfftfreq(n_points, d=dx), dtype=np.float64)
    dn = 1.0 / length
    band = n >= config.n_min_cycles_per_m
    band[-1] = False  # the Nyquist term has no phase freedom; leave it out
    amplitude = np.zeros_like(n)
    amplitude[band] = np.sqrt(2.0 * iso8608_psd(n[band], gd_n0, config.n0_cycles_per_m, config.waviness) * dn)
    phase = rng.uniform(0.0, 2.0 * np.pi, size=n.size)
    # irfft(X)[j] = (1/N) Σ X_k e^{2πi kj/N} (+ conjugates): X_k = N/2 · a_k e^{iφ_k} gives Σ a_k cos(…).
    spectrum = 0.5 * n_points * amplitude * np.exp(1j * phase)
    heights = np.fft.irfft(spectrum, n=n_points)
    n_keep = int(np.ceil((x_end_m - x_start_m) / dx)) + 2
    return RoadProfile(x_start_m, dx, heights[:n_keep].copy(), road_class)
