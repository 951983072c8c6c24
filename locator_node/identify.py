"""Modal identification from free decay: matrix pencil (parametric, sub-bin) and FFT peak (fallback).

Why parametric: a 32 s window resolves 1/32 Hz by FFT, but the local modes (ζ 3.6–4.7 %) ring for
well under a second and 0.5 m of pier scour moves M6 by 0.03 Hz. Fitting damped exponentials to
the decay reads the frequency off the poles instead of off a bin grid.

All functions are array functions in the manner of ``scipy.signal``: samples in, numbers out.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, replace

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
class ModalEstimate:
    """One mode identified in one free-vibration window — the Python twin of the message
    ``scour_msgs/ModalEstimate``. Identification fills the fit; the locator names the mode and
    sensor (``at``) and, once a baseline exists, the shift and its score (``scored``)."""

    frequency_hz: float
    damping_ratio: float
    quality: float
    """0..1: share of the windowed signal's energy the fitted model explains."""
    method: str
    sigma_hz: float = math.nan
    """This window's own frequency uncertainty (1σ, Hz): Cramér–Rao bound of a damped sinusoid
    at the fit's residual noise, plus the spread over model orders (stabilisation). NaN: unknown."""
    mode: str = ""
    sensor: str = ""
    shift_percent: float = math.nan
    """Shift from the baseline, % (NaN while the baseline is being learnt)."""
    z: float = math.nan
    """Standardised shift against the baseline (NaN while learning)."""

    @property
    def valid(self) -> bool:
        """False for a mode that was not identified in this window (``missing``)."""
        return math.isfinite(self.frequency_hz)

    @classmethod
    def missing(cls, mode: str, sensor: str) -> ModalEstimate:
        return cls(math.nan, math.nan, 0.0, "", mode=mode, sensor=sensor)

    def at(self, mode: str, sensor: str) -> ModalEstimate:
        return replace(self, mode=mode, sensor=sensor)

    def scored(self, shift_percent: float, z: float) -> ModalEstimate:
        return replace(self, shift_percent=shift_percent, z=z)

    def to_json(self) -> dict[str, float | str]:
        return asdict(self)

    @classmethod
    def from_json(cls, d: dict[str, float | str]) -> ModalEstimate:
        return cls(**d)  # type: ignore[arg-type]


def matrix_pencil(x: NDArray[np.float64], fs: float, order: int = 16) -> tuple[list[Pole], float]:
    """Damped-exponential poles of x by the matrix pencil method (SVD-truncated to ``order``).

    Returns the poles of positive frequency and the share of energy the fitted model explains.
    """
    return matrix_pencil_orders(x, fs, (order,))[0]


def matrix_pencil_orders(
    x: NDArray[np.float64], fs: float, orders: tuple[int, ...]
) -> list[tuple[list[Pole], float]]:
    """``matrix_pencil`` at several model orders from one SVD of the Hankel matrix (the SVD is
    most of the cost, and every order truncates the same one: the results are those of separate
    calls, bit for bit). Raises ValueError if x is too short for the largest order."""
    x = np.asarray(x, dtype=np.float64)
    n = x.size
    if n < 4 * max(orders):
        raise ValueError(f"matrix pencil needs at least {4 * max(orders)} samples, got {n}")
    L = n // 3
    Y = np.lib.stride_tricks.sliding_window_view(x, L + 1)  # (n − L) × (L + 1) Hankel
    _, s, vh = np.linalg.svd(Y, full_matrices=False)
    rank = int(np.sum(s > s[0] * 1e-10))
    k = np.arange(n)
    out = []
    for order in orders:
        m = min(order, rank)
        V = vh[:m].conj().T
        V1, V2 = V[:-1], V[1:]
        z = np.linalg.eigvals(np.linalg.pinv(V1) @ V2)
        z = z[np.abs(z) > 1e-8]
        # Residues by least squares on the Vandermonde basis.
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
        out.append((poles, explained))
    return out


def usable(x: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """x as float64 scaled to a peak of 1, or None if it cannot be fitted (too short, non-finite,
    all zero, too large to square). Frequencies, damping and energy shares are scale-free."""
    x = np.asarray(x, dtype=np.float64)
    if x.size < 16 or not np.all(np.isfinite(x)):
        return None
    scale = float(np.max(np.abs(x)))
    if not 0 < scale < math.inf:
        return None
    return x / scale


def _in_band(
    poles: list[Pole],
    band_hz: tuple[float, float],
    exclude_hz: tuple[tuple[float, float], ...],
    max_damping: float,
) -> list[Pole]:
    """Physical poles inside the band and outside every excluded interval."""
    lo, hi = band_hz
    return [
        p
        for p in poles
        if lo <= p.frequency_hz <= hi
        and 0 < p.damping_ratio < max_damping
        and not any(a <= p.frequency_hz <= b for a, b in exclude_hz)
    ]


def fft_peak(
    x: NDArray[np.float64],
    fs: float,
    band_hz: tuple[float, float],
    interpolate: bool = True,
    exclude_hz: tuple[tuple[float, float], ...] = (),
) -> ModalEstimate | None:
    """Largest FFT peak inside the band (outside every excluded interval), optionally refined by
    parabolic interpolation of log |X|."""
    scaled = usable(x)
    if scaled is None:
        return None
    x = scaled
    spec = np.abs(np.fft.rfft(x - x.mean()))
    f = np.fft.rfftfreq(x.size, 1.0 / fs)
    inside = (f >= band_hz[0]) & (f <= band_hz[1])
    for a, b in exclude_hz:
        inside &= ~((f >= a) & (f <= b))
    sel = np.flatnonzero(inside)
    if sel.size < 3:
        return None
    k = int(sel[np.argmax(spec[sel])])
    freq = float(f[k])
    if interpolate and 0 < k < spec.size - 1:
        a, b, c = np.log(spec[k - 1 : k + 2] + 1e-300)
        denom = a - 2 * b + c
        if denom < 0:  # the vertex of a peak lies within half a bin of its top bin (else: flat top)
            freq += float(np.clip(0.5 * (a - c) / denom, -0.5, 0.5)) * (f[1] - f[0])
            freq = float(np.clip(freq, *band_hz))  # coarse bins: the vertex may sit past the band edge
    quality = float(spec[k] ** 2 / max(np.sum(spec[sel] ** 2), 1e-300))
    return ModalEstimate(freq, float("nan"), quality, "fft")


def crlb_sigma_hz(
    amplitude: float, damping_ratio: float, frequency_hz: float, noise_sigma: float, fs: float, n: int
) -> float:
    """Cramér–Rao bound on the frequency (Hz) of A·e^(−t/τ)·cos(ωt+φ) in white noise of σ per sample.

    Fisher information of ω ≈ A²/(2σ²)·Σ t_k² e^(−2t_k/τ) (phase and decay decoupled), which is
    what makes the heavily damped local modes hard: their information dies with τ ≈ 0.2–0.4 s.
    """
    if not (amplitude > 0 and noise_sigma > 0):
        return float("nan")
    w = 2 * math.pi * frequency_hz
    tau = 1.0 / max(damping_ratio * w, 1e-9)
    t = np.arange(n) / fs
    info = amplitude**2 / (2 * noise_sigma**2) * float(np.sum(t**2 * np.exp(-2 * t / tau)))
    return float(1.0 / (2 * math.pi * math.sqrt(info))) if info > 0 else float("nan")


@functools.lru_cache(maxsize=64)
def _butter(order: int, cutoff_hz: float, btype: str, fs: float) -> NDArray[np.float64]:
    """A Butterworth design, once per (order, cutoff, type, rate): designing costs ~8 ms, every mode of
    every window asks for the same few."""
    sos = scipy.signal.butter(order, cutoff_hz, btype, fs=fs, output="sos")
    return sos


def white_noise_sigma(x: NDArray[np.float64], fs: float) -> float:
    """σ per sample of the white measurement noise in x, read off its top 40 % of bandwidth
    (above 0.6 × Nyquist the Rayleigh-damped structure has nothing left)."""
    sos = _butter(8, 0.6 * fs / 2, "highpass", fs)
    return float(np.std(scipy.signal.sosfilt(sos, x)[64:]) / math.sqrt(0.4))


def decimate_causal(x: NDArray[np.float64], fs: float, fs_target: float) -> tuple[NDArray[np.float64], float]:
    """Causal anti-alias low-pass (8th-order Butterworth at 0.4 × the new rate) and decimation.

    Causal, not zero-phase: a free decay through a linear filter is still a sum of the same poles
    (plus the filter's own, fast-dying ones), whereas filtfilt's backward pass smears the start of
    the window, where the local modes keep all their information.
    """
    q = max(1, round(fs / fs_target))
    if q == 1:
        return x, fs
    sos = _butter(8, 0.4 * fs / q, "lowpass", fs)
    return scipy.signal.sosfilt(sos, x)[::q], fs / q


def free_decay_mode(
    x: NDArray[np.float64],
    fs: float,
    band_hz: tuple[float, float],
    window_s: float,
    fs_target: float,
    orders: tuple[int, ...] = (24, 30, 36),
    max_damping: float = 0.2,
    exclude_hz: tuple[tuple[float, float], ...] = (),
) -> ModalEstimate | None:
    """One mode from a free decay: matrix pencil of the whole (decimated) signal at several model
    orders, with a stabilisation rule.

    Per order, the pole in ``band_hz`` (outside ``exclude_hz``) carrying the most energy (A²τ) is
    taken — at its own sensor a local mode dominates its band whichever way scour moved it; the
    mode counts as identified when at least two orders agree within 1 % in frequency and within
    max(0.005, 25 %) in damping ratio — a noise pole does not persist across orders (the classic
    stabilisation-diagram rule; frequency alone let a weak near-undamped noise pole through when a
    pass barely excited M6: −14 % in one healthy window of the study). The estimate is the median
    over the stable orders; ``sigma_hz`` is the
    Cramér–Rao bound at the window's white-noise floor combined with the spread over orders.
    No band-pass: the pencil models every mode present, so neighbours do not bias this one.
    """
    lo, hi = band_hz
    if not 0 < lo < hi < fs / 2:
        raise ValueError(f"band {band_hz} Hz must lie in (0, {fs / 2}) Hz")
    scaled = usable(x)
    if scaled is None:
        return None
    x = scaled
    y, fs_d = decimate_causal(x[: round(window_s * fs) + 1], fs, fs_target)
    n = y.size
    picks: list[tuple[Pole, float, int]] = []
    fits: list[tuple[int, list[Pole], float]] = []
    usable_orders = tuple(o for o in orders if y.size >= 4 * o)
    if usable_orders:
        try:
            fits = [
                (o, p, e)
                for o, (p, e) in zip(usable_orders, matrix_pencil_orders(y, fs_d, usable_orders), strict=True)
            ]
        except np.linalg.LinAlgError:
            fits = []
    for order, poles, explained in fits:
        inside = _in_band(poles, band_hz, exclude_hz, max_damping)
        if inside:
            best = max(inside, key=lambda p: p.amplitude**2 / (p.damping_ratio * p.frequency_hz))
            picks.append((best, explained, order))
    if not picks:
        return None
    med = float(np.median([p.frequency_hz for p, _, _ in picks]))
    zeta_med = float(np.median([p.damping_ratio for p, _, _ in picks]))
    stable = [
        (p, e, o)
        for p, e, o in picks
        if abs(p.frequency_hz - med) <= 0.01 * med
        and abs(p.damping_ratio - zeta_med) <= max(0.005, 0.25 * zeta_med)
    ]
    if len(stable) < min(2, len(orders)):
        return None
    f = np.array([p.frequency_hz for p, _, _ in stable])
    freq = float(np.median(f))
    zeta = float(np.median([p.damping_ratio for p, _, _ in stable]))
    amp = float(np.median([p.amplitude for p, _, _ in stable]))
    explained = float(np.median([e for _, e, _ in stable]))
    crlb = crlb_sigma_hz(amp, zeta, freq, white_noise_sigma(x, fs) * math.sqrt(0.8 * fs_d / fs), fs_d, n)
    spread = float(np.std(f, ddof=1)) if f.size > 1 else 0.0
    sigma = math.sqrt(crlb**2 + spread**2) if math.isfinite(crlb) else float("nan")
    quality = float(np.clip(explained, 0.0, 1.0)) * len(stable) / len(orders)
    return ModalEstimate(freq, zeta, quality, "pencil", sigma)
