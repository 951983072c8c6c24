"""Modal identification from free decay: matrix pencil (parametric, sub-bin) and FFT peak (fallback).

Why parametric: a 32 s window resolves 1/32 Hz by FFT, but the local modes (ζ 3.6–4.7 %) ring for
well under a second and 0.5 m of pier scour moves M6 by 0.03 Hz. Fitting damped exponentials to
the decay reads the frequency off the poles instead of off a bin grid.

All functions are array functions in the manner of ``scipy.signal``: samples in, numbers out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.signal
from numpy.typing import NDArray


@dataclass(frozen=True)
class Pole:
    frequency_hz: float
    """Undamped natural frequency |s|/2π of the pole s = ln(z)·fs, Hz."""
    damping_ratio: float
    amplitude: float
    """|residue| of this pole in the (decimated) signal, in signal units."""


@dataclass(frozen=True)
class ModeEstimate:
    frequency_hz: float
    damping_ratio: float
    quality: float
    """0..1: share of the windowed signal's energy the fitted model explains."""
    method: str


def _decimate(x: NDArray[np.float64], fs: float, f_max: float) -> tuple[NDArray[np.float64], float]:
    """Anti-alias and decimate so that f_max sits well below the new Nyquist frequency."""
    q = max(1, int(fs / (8.0 * f_max)))
    if q == 1:
        return x, fs
    y = scipy.signal.decimate(x, q, ftype="fir", zero_phase=True) if q <= 13 else x[::q]
    return np.asarray(y, dtype=np.float64), fs / q


def matrix_pencil(x: NDArray[np.float64], fs: float, order: int = 16) -> tuple[list[Pole], float]:
    """Damped-exponential poles of x by the matrix pencil method (SVD-truncated to ``order``).

    Returns the poles of positive frequency and the share of energy the fitted model explains.
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.size
    if n < 4 * order:
        raise ValueError(f"matrix pencil needs at least {4 * order} samples, got {n}")
    L = n // 3
    Y = np.lib.stride_tricks.sliding_window_view(x, L + 1)  # (n − L) × (L + 1) Hankel
    _, s, vh = np.linalg.svd(Y, full_matrices=False)
    m = min(order, int(np.sum(s > s[0] * 1e-10)))
    V = vh[:m].conj().T
    V1, V2 = V[:-1], V[1:]
    z = np.linalg.eigvals(np.linalg.pinv(V1) @ V2)
    z = z[np.abs(z) > 1e-8]
    # Residues by least squares on the Vandermonde basis.
    k = np.arange(n)
    Z = z[None, :] ** k[:, None]
    res, *_ = np.linalg.lstsq(Z, x.astype(complex), rcond=None)
    fit = (Z @ res).real
    explained = float(1.0 - np.sum((x - fit) ** 2) / max(np.sum(x**2), 1e-300))
    poles = []
    for zi, ri in zip(z, res, strict=True):
        s_ = np.log(zi) * fs
        w = abs(s_)  # undamped natural frequency |s|, comparable with the FE eigenvalue
        if s_.imag <= 0 or w == 0:
            continue
        poles.append(
            Pole(
                frequency_hz=w / (2 * math.pi),
                damping_ratio=float(-s_.real / w),
                amplitude=float(2 * abs(ri)),
            )
        )
    return poles, explained


def identify_mode(
    x: NDArray[np.float64],
    fs: float,
    band_hz: tuple[float, float],
    exclude_hz: tuple[tuple[float, float], ...] = (),
    order: int = 16,
    max_damping: float = 0.2,
) -> ModeEstimate | None:
    """The strongest physical pole inside ``band_hz`` (outside every ``exclude_hz`` interval).

    The signal is band-passed (zero phase) around the band and decimated before the pencil, so
    the fitted model spends its order on this mode, not on the rest of the spectrum.
    """
    lo, hi = band_hz
    if not 0 < lo < hi < fs / 2:
        raise ValueError(f"band {band_hz} Hz must lie in (0, {fs / 2}) Hz")
    x = np.asarray(x, dtype=np.float64)
    if x.size < 16 or not np.all(np.isfinite(x)):
        return None
    edge_lo, edge_hi = 0.7 * lo, min(1.3 * hi, 0.45 * fs)
    sos = scipy.signal.butter(4, (edge_lo, edge_hi), "bandpass", fs=fs, output="sos")
    y = scipy.signal.sosfiltfilt(sos, x - x.mean())
    y, fs_d = _decimate(y, fs, edge_hi)
    try:
        poles, explained = matrix_pencil(y, fs_d, order=order)
    except (ValueError, np.linalg.LinAlgError):
        return None
    inside = [
        p
        for p in poles
        if lo <= p.frequency_hz <= hi
        and 0 < p.damping_ratio < max_damping
        and not any(a <= p.frequency_hz <= b for a, b in exclude_hz)
    ]
    if not inside:
        return None
    best = max(inside, key=lambda p: p.amplitude / max(p.damping_ratio, 1e-3) ** 0.5)
    return ModeEstimate(best.frequency_hz, best.damping_ratio, float(np.clip(explained, 0.0, 1.0)), "pencil")


def fft_peak(
    x: NDArray[np.float64], fs: float, band_hz: tuple[float, float], interpolate: bool = True
) -> ModeEstimate | None:
    """Largest FFT peak inside the band, optionally refined by parabolic interpolation of log |X|."""
    x = np.asarray(x, dtype=np.float64)
    if x.size < 16 or not np.all(np.isfinite(x)):
        return None
    spec = np.abs(np.fft.rfft(x - x.mean()))
    f = np.fft.rfftfreq(x.size, 1.0 / fs)
    sel = np.flatnonzero((f >= band_hz[0]) & (f <= band_hz[1]))
    if sel.size < 3:
        return None
    k = int(sel[np.argmax(spec[sel])])
    freq = float(f[k])
    if interpolate and 0 < k < spec.size - 1:
        a, b, c = np.log(spec[k - 1 : k + 2] + 1e-300)
        denom = a - 2 * b + c
        if denom < 0:
            freq += float(0.5 * (a - c) / denom) * (f[1] - f[0])
    quality = float(spec[k] ** 2 / max(np.sum(spec[sel] ** 2), 1e-300))
    return ModeEstimate(freq, float("nan"), quality, "fft")
