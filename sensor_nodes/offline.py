"""What the sensor nodes hand the locator, computed offline: noisy signals and free-vibration windows.

The study, the report and the tests need the same chain the nodes run (seeded noise per sensor at a
set SNR → the departure detector on the noisy signal → the window from the departure on); one
function keeps their noise seeds (``seed * 10 + column``) and their cut the same.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from sensor_nodes.departure import detect_departure
from sensor_nodes.noise import REFERENCE_POWER_M2S4, NoiseSource, noise_sigma


@dataclass(frozen=True)
class SensorWindow:
    noisy: NDArray[np.float64]
    """The whole noisy signal of the pass."""
    departure_index: int | None
    """Sample the detector dated the departure at (None: not detected)."""

    @property
    def window(self) -> NDArray[np.float64] | None:
        """Free vibration from the detected departure on (None if no departure was seen)."""
        return None if self.departure_index is None else self.noisy[self.departure_index :]


def sensor_windows(
    accel: NDArray[np.float64],
    sensors: list[str],
    snr: float,
    seed: int,
    fs: float,
    power: dict[str, float] | None = None,
) -> dict[str, SensorWindow]:
    """Per sensor (columns of ``accel``): white noise at ``snr`` against the reference ``power``
    (m²/s⁴ per sensor; default: the default bridge's at 1 kHz), seeded ``seed * 10 + column``, and
    the departure detected on the result."""
    power = power or REFERENCE_POWER_M2S4
    out = {}
    for j, s in enumerate(sensors):
        x = NoiseSource(noise_sigma(snr, power[s]), seed * 10 + j).add(accel[:, j])
        ev = detect_departure(x, fs)
        out[s] = SensorWindow(x, None if ev is None else ev.sample_index)
    return out
