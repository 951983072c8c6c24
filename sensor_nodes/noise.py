"""Measurement noise: white Gaussian at a set signal-to-noise ratio, seeded.

SNR is a power ratio, SNR = P_signal / P_noise, with P_signal the mean-square acceleration of the
sensor's 32 s free-vibration window in a *reference pass* (30 km/h, class A road, healthy bridge,
seed 0). The noise σ is then fixed per sensor, as a real accelerometer's noise floor is: a heavier
or faster truck gives a higher effective SNR, a lighter one a lower.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from scour_sim_node.config import BridgeConfig, PassSpec, SimulationConfig


@lru_cache(maxsize=4)
def reference_power(
    sim: SimulationConfig | None = None, bridge: BridgeConfig | None = None
) -> dict[str, float]:
    """Mean-square acceleration (m²/s⁴) per sensor over the reference pass's free-vibration window."""
    from scour_sim_node.vbi import Pass

    sim = sim or SimulationConfig()
    p = Pass(PassSpec(speed_kmh=30.0, road_class="A", seed=0), bridge=bridge, sim=sim)
    r = p.run()
    i0 = int(np.ceil(r.departure_time / sim.dt))
    n = round(min(32.0, sim.free_vibration_s) / sim.dt)
    window = r.accel[i0 : i0 + n]
    return {s.name: float(np.mean(window[:, j] ** 2)) for j, s in enumerate(sim.sensors)}


def noise_sigma(snr: float, signal_power: float) -> float:
    """σ of white noise that gives ``snr`` (power ratio) against ``signal_power``."""
    if not (np.isfinite(snr) and 1e-6 <= snr <= 1e12):
        raise ValueError(f"snr = {snr}: must be a positive power ratio between 1e-6 and 1e12")
    if not (np.isfinite(signal_power) and signal_power >= 0):
        raise ValueError(f"signal power = {signal_power}: must be finite and ≥ 0")
    return float(np.sqrt(signal_power / snr))


class NoiseSource:
    """Seeded white Gaussian noise of fixed σ, drawn block by block (same seed → same noise)."""

    def __init__(self, sigma: float, seed: int) -> None:
        self.sigma = float(sigma)
        self._rng = np.random.default_rng(seed)

    def add(self, block: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(block, dtype=np.float64) + self.sigma * self._rng.standard_normal(len(block))
