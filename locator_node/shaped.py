"""Local modes told by their shape over all the sensors at once, not by their strength at one.

Why: on a bridge whose local modes lie close together (the three-span example's four within 9 %,
11.7–12.8 Hz, each ringing with a half-power width of ≈ 1 Hz), every support's sensor carries its
neighbours' poles too, and the most energetic pole in its band is often a neighbour's (1 m at the
west abutment was 5 of 5 times "undetermined": its sensor's pencil took pier 2's pole at one model
order and its own at the next). Here all the sensors' windows are fitted together by one
multi-channel matrix pencil (the block-Hankel matrix of every channel, one SVD: the poles are the
bridge's, common to all channels, and each pole's residues at the sensors are its shape); a pole is
a support's local mode only if that shape looks like the support's design shape (MAC) more than
like any other's, and the strongest such pole is taken. The paper's bridge does not use this (its
sensors were placed so that each reads its own mode; its committed studies were made without).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from locator_node.identify import (
    ModalEstimate,
    crlb_sigma_hz,
    decimate_causal,
    usable,
    white_noise_sigma,
)

JOINT_ORDERS = (30, 40, 50)
"""Model orders of the joint fit: five channels show more modes than one (every local mode, the
deck modes), so more than a single sensor's 24–36."""
SHAPE_MARGIN = 0.1
"""A pole whose shape fits another support's better than its own by this much MAC is that
support's (the three-span's most alike pair, pier 2 and the east abutment, have MAC 0.75 at the
sensors)."""
SHAPE_MIN_MAC = 0.5
"""Below this MAC with its own shape a pole is no support's local mode (a deck mode, or noise)."""
SAME_POLE = 0.01
"""Poles of two model orders within 1 % in frequency are one pole (the stabilisation rule)."""


def mac(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """Modal assurance criterion of two amplitude vectors (0 when either is zero)."""
    den = float(a @ a) * float(b @ b)
    return float(a @ b) ** 2 / den if den > 0 else 0.0


@dataclass(frozen=True)
class JointPole:
    frequency_hz: float
    damping_ratio: float
    amplitudes: tuple[float, ...]
    """|residue| at each sensor of the fit (``JointFit.sensors``), signal units: its shape."""
    energy: float
    """Σ over the channels (each at unit RMS) of A²τ: how much of the windows it carries."""


@dataclass(frozen=True)
class JointFit:
    """One window's sensors fitted together at every model order."""

    sensors: tuple[str, ...]
    orders: tuple[tuple[tuple[JointPole, ...], float], ...]
    """Per model order: the poles of positive frequency and the energy share the fit explains."""
    noise_sigma: tuple[float, ...]
    """White-noise σ per decimated sample at each sensor, signal units."""
    n: int
    fs_hz: float
    """The decimated rate."""


def joint_fit(
    windows: dict[str, NDArray[np.float64]],
    fs: float,
    window_s: float,
    fs_target: float,
    orders: tuple[int, ...] = JOINT_ORDERS,
) -> JointFit | None:
    """Every sensor's free decay (``window_s`` of it, decimated to ``fs_target``) in one
    multi-channel matrix pencil; None with fewer than two usable sensors or too short windows."""
    names, rows, units, noise = [], [], [], []
    for sensor, x in windows.items():
        scaled = usable(x)
        if scaled is None:
            continue
        y, fs_d = decimate_causal(scaled[: round(window_s * fs) + 1], fs, fs_target)
        if y.size < 4 * min(orders) or scaled.size <= 128:
            continue  # too short to fit, or to read its noise floor from
        peak = float(np.max(np.abs(np.asarray(x, dtype=np.float64))))
        names.append(sensor)
        rows.append(y)
        units.append(peak)
        noise.append(white_noise_sigma(scaled, fs) * math.sqrt(0.8 * fs_d / fs) * peak)
    n = min((r.size for r in rows), default=0)
    fit = tuple(o for o in orders if n >= 4 * o)
    if len(rows) < 2 or not fit:
        return None
    X = np.array([r[:n] for r in rows])
    rms = np.sqrt(np.mean(X**2, axis=1))
    if not np.all(rms > 0):
        return None
    X /= rms[:, None]  # every channel counts alike in the SVD, whatever its level
    unit = np.array(units) * rms
    try:
        fits = _pencil(X, fs_d, fit, unit)
    except np.linalg.LinAlgError:
        return None
    return JointFit(tuple(names), fits, tuple(noise), n, fs_d)


def _pencil(
    X: NDArray[np.float64], fs: float, orders: tuple[int, ...], unit: NDArray[np.float64]
) -> tuple[tuple[tuple[JointPole, ...], float], ...]:
    """Multi-channel matrix pencil: poles from the stacked Hankel matrices' right singular vectors
    (shift invariance along time holds in every channel), residues per channel by least squares."""
    n = X.shape[1]
    L = n // 3
    Y = np.vstack([np.lib.stride_tricks.sliding_window_view(x, L + 1) for x in X])
    _, s, vh = np.linalg.svd(Y, full_matrices=False)
    rank = int(np.sum(s > s[0] * 1e-10))
    k = np.arange(n)
    out = []
    for order in orders:
        V = vh[: min(order, rank)].conj().T
        z = np.linalg.eigvals(np.linalg.pinv(V[:-1]) @ V[1:])
        z = z[np.abs(z) > 1e-8]
        Z = z[None, :] ** k[:, None]
        res, *_ = np.linalg.lstsq(Z, X.T.astype(complex), rcond=None)
        explained = float(1.0 - np.sum((X.T - (Z @ res).real) ** 2) / max(float(np.sum(X**2)), 1e-300))
        poles = []
        for zi, r in zip(z, res, strict=True):
            s_ = np.log(zi) * fs
            w = abs(s_)
            if s_.imag <= 0 or w == 0:
                continue
            zeta = float(-s_.real / w)
            amp = 2.0 * np.abs(r)
            energy = float(np.sum(amp**2)) / (zeta * w) if zeta > 0 else 0.0
            poles.append(JointPole(w / (2 * math.pi), zeta, tuple(float(a) for a in amp * unit), energy))
        out.append((tuple(poles), explained))
    return tuple(out)


def _agrees(seed: JointPole, p: JointPole) -> bool:
    return abs(p.frequency_hz - seed.frequency_hz) <= SAME_POLE * seed.frequency_hz and abs(
        p.damping_ratio - seed.damping_ratio
    ) <= max(0.005, 0.25 * seed.damping_ratio)


def _clusters(inside: list[list[tuple[JointPole, float]]]) -> list[list[tuple[JointPole, float]]]:
    """Poles (with their order's energy share) grouped across orders, strongest first, each
    order at most once per group."""
    ranked = sorted(
        ((p, e, k) for k, poles in enumerate(inside) for p, e in poles), key=lambda t: -t[0].energy
    )
    groups: list[tuple[list[tuple[JointPole, float]], set[int]]] = []
    for p, explained, k in ranked:
        home = next((g for g in groups if k not in g[1] and _agrees(g[0][0][0], p)), None)
        if home is None:
            groups.append(([(p, explained)], {k}))
        else:
            home[0].append((p, explained))
            home[1].add(k)
    return [g for g, _ in groups]


def shaped_mode(
    mode: str,
    own: str,
    fit: JointFit,
    shapes: dict[str, dict[str, float]],
    band_hz: tuple[float, float],
    exclude_hz: tuple[tuple[float, float], ...] = (),
    max_damping: float = 0.2,
) -> ModalEstimate | None:
    """``mode``'s pole (its frequency read at its own sensor ``own``): stable over two orders, in
    band and outside the excluded intervals, shaped like ``mode`` over the sensors of the fit
    (``shapes``: local mode → sensor → design |φ|; ``SHAPE_MIN_MAC``, no rival better by
    ``SHAPE_MARGIN``), the strongest such. None when no pole qualifies."""
    cols = [i for i, s in enumerate(fit.sensors) if s in shapes[mode]]
    if own not in fit.sensors or len(cols) < 2:
        return None
    lo, hi = band_hz
    inside = [
        [
            (p, explained)
            for p in poles
            if lo <= p.frequency_hz <= hi
            and 0 < p.damping_ratio < max_damping
            and not any(a <= p.frequency_hz <= b for a, b in exclude_hz)
        ]
        for poles, explained in fit.orders
    ]
    design = {k: np.array([shape.get(fit.sensors[i], 0.0) for i in cols]) for k, shape in shapes.items()}
    best: tuple[float, list[tuple[JointPole, float]]] | None = None
    for cluster in _clusters(inside):
        if len(cluster) < min(2, len(fit.orders)):
            continue
        seen = np.median([[p.amplitudes[i] for i in cols] for p, _ in cluster], axis=0)
        score = {k: mac(seen, d) for k, d in design.items()}
        if score[mode] < SHAPE_MIN_MAC or max(score.values()) - score[mode] >= SHAPE_MARGIN:
            continue
        energy = float(np.median([p.energy for p, _ in cluster]))
        if best is None or energy > best[0]:
            best = (energy, cluster)
    return None if best is None else _estimate(best[1], fit, fit.sensors.index(own))


def _estimate(cluster: list[tuple[JointPole, float]], fit: JointFit, own: int) -> ModalEstimate:
    """The cluster as an estimate: medians; σ from the Cramér–Rao bound at the own sensor and the
    orders' spread."""
    freqs = np.array([p.frequency_hz for p, _ in cluster])
    freq = float(np.median(freqs))
    zeta = float(np.median([p.damping_ratio for p, _ in cluster]))
    amp = float(np.median([p.amplitudes[own] for p, _ in cluster]))
    explained = float(np.median([e for _, e in cluster]))
    crlb = crlb_sigma_hz(amp, zeta, freq, fit.noise_sigma[own], fit.fs_hz, fit.n)
    spread = float(np.std(freqs, ddof=1)) if freqs.size > 1 else 0.0
    sigma = math.hypot(crlb, spread) if math.isfinite(crlb) else float("nan")
    quality = float(np.clip(explained, 0.0, 1.0)) * len(cluster) / len(fit.orders)
    return ModalEstimate(freq, zeta, quality, "pencil-joint", sigma)
