"""Amplitude spectra for people to look at (the Foxglove bridge's live per-sensor spectra)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

SPECTRUM_MAX_HZ = 40.0
"""Upper end of the live spectra (the deck and local modes lie below it)."""


def amplitude_spectrum(
    x: NDArray[np.float64], fs: float, max_hz: float = SPECTRUM_MAX_HZ
) -> tuple[list[float], list[float]]:
    """One-sided amplitude spectrum (Hann window, amplitude-corrected) up to ``max_hz``."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 8:
        return [], []
    w = np.hanning(x.size)
    spec = 2.0 * np.abs(np.fft.rfft((x - x.mean()) * w)) / w.sum()
    f = np.fft.rfftfreq(x.size, 1.0 / fs)
    keep = f <= max_hz
    return f[keep].tolist(), spec[keep].tolist()
