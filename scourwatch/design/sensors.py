"""Where to mount a bridge's accelerometers, and how little scour they would see (``scourwatch design``).

For each support: the height on its column where its local mode's horizontal shape peaks (the
anti-node: the most of the mode per unit of sensor noise); one more sensor for the global sway
mode M1 at deck level, on the support nearest mid-deck. For each, the smallest scour depth whose
frequency shift stands above the sensor's noise at the locator's one-window false-alarm rate:

    σ_f = Cramér–Rao bound of the mode's free decay (``locator_node.identify.crlb_sigma_hz``) at
          its amplitude after a truck leaves (healthy VBI passes of the bridge, median), in white
          noise of the sensor's density over the band up to Nyquist;
    d_min = z* · σ_f / |∂f/∂d|, ∂f/∂d from the sensitivity of the mode to its support's scour
          (``support_modes``, one spring spacing), z* the one-sided threshold of a 0.1 % false
          alarm per window; after a day of W windows, σ_f / √W (independent windows averaged).

This is the sensor-noise limit only, to first order in depth: traffic, temperature and frost add
scatter of their own that the studies measure; a shift grows faster than linearly with depth, so a
deep d_min is pessimistic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.stats

from bridge_model.config import BridgeConfig, ScourState, SensorSpec
from bridge_model.fem.bridge import layout_of
from bridge_model.fem.support_modes import SupportModes, support_modes
from bridge_model.layout import BridgeLayout
from locator_node.identify import crlb_sigma_hz
from scour_sim_node.config import PassSpec, SimulationConfig
from scour_sim_node.modal import ModalBasis, decay_poles, modal_basis
from scour_sim_node.vbi import Pass

G = 9.80665
F_MAX_HZ = 60.0
"""The modes kept for the free decay: the local modes of integral bridges lie below ≈ 30 Hz."""
TIE = 1e-3
"""Shapes within this share of the peak are the same peak (the deck sways as one)."""
FALSE_ALARM_PER_WINDOW = 1e-3
"""The locator's default target (``LocatorConfig.false_alarm_rate``): sets z*."""


@dataclass(frozen=True)
class Placement:
    """One proposed sensor and what it would see."""

    sensor: SensorSpec
    mode: str
    """The mode it is placed for: a support's name (its local mode) or M1."""
    frequency_hz: float
    amplitude_m_s2: float
    """The mode's acceleration amplitude there as a truck leaves (median over the passes)."""
    sigma_hz: float
    """One window's frequency uncertainty from the sensor's noise (Cramér–Rao), Hz."""
    slope_hz_per_m: float
    """∂f/∂d of the mode for ``slope_support``'s scour, Hz/m."""
    slope_support: str
    """Its own support (a local mode); for M1 the support whose scour moves it most."""
    min_depth_window_m: float
    min_depth_day_m: float


@dataclass(frozen=True)
class Design:
    bridge: str
    noise_density_ug: float
    windows_per_day: int
    z_star: float
    placements: tuple[Placement, ...]


def propose(
    config: BridgeConfig,
    noise_density_ug: float,
    windows_per_day: int = 96,
    window_s: float = 32.0,
    passes: int = 5,
    seed: int = 0,
) -> Design:
    """One sensor per support at its local mode's anti-node and one for M1 (see the module)."""
    if not (math.isfinite(noise_density_ug) and noise_density_ug > 0):
        raise ValueError(f"noise density {noise_density_ug}: must be a positive number of µg/√Hz")
    if windows_per_day < 1 or passes < 1 or not window_s > 0:
        raise ValueError("windows per day, passes and the window length must be positive")
    layout, h = layout_of(config), config.mesh.element_m
    candidates = [
        SensorSpec(f"{s.name}@{k}", s.name, k * h)
        for s in layout.supports
        for k in range(round(s.column_height_m / h) + 1)
    ]
    sim = SimulationConfig(sensors=(candidates[0],))
    basis = modal_basis(config, ScourState(), tuple(candidates), f_max_hz=F_MAX_HZ)
    report = support_modes(config, {})
    amplitude = _amplitudes(config, basis, sim, passes, seed)
    fs = 1.0 / sim.dt
    sigma_noise = noise_density_ug * 1e-6 * G * math.sqrt(fs / 2.0)
    z_star = float(-scipy.stats.norm.ppf(FALSE_ALARM_PER_WINDOW))
    out: list[Placement] = []
    wanted = [(report.local_names[s.name], s.name) for s in layout.supports] + [("M1", "")]
    for mode, support in wanted:
        f = report.modes[mode]
        k = int(np.argmin(np.abs(basis.omega / (2 * math.pi) - f)))
        c = _anti_node(candidates, basis, k, layout, support)
        slope, slope_support = _slope(report, mode, support)
        a = float(amplitude[c, k])
        sigma = crlb_sigma_hz(a, float(basis.zeta[k]), f, sigma_noise, fs, round(window_s * fs))
        d1 = z_star * sigma / abs(slope) if slope else math.inf
        spec = candidates[c]
        sensor = SensorSpec(f"S{len(out) + 1}", spec.support, spec.height_m)
        out.append(Placement(sensor, mode, f, a, sigma, slope, slope_support,
                             d1, d1 / math.sqrt(windows_per_day)))  # fmt: skip
    return Design(layout.name, noise_density_ug, windows_per_day, z_star, tuple(out))


def _amplitudes(
    config: BridgeConfig, basis: ModalBasis, sim: SimulationConfig, passes: int, seed: int
) -> np.ndarray:
    """Candidates × modes: each mode's acceleration amplitude at each candidate as a truck leaves
    (median over ``passes`` healthy VBI passes at 40–90 km/h on class A–B roads)."""
    rng = np.random.default_rng([seed, 28])
    per_pass = []
    for _ in range(passes):
        spec = PassSpec(
            float(rng.uniform(40, 90)), str(rng.choice(["A", "B"])), int(rng.integers(2**31)), ScourState()
        )
        u0, v0, _ = Pass(spec, config, sim).departure_state()
        _, acc = decay_poles(basis, u0, v0)
        per_pass.append(np.abs(acc)[None, :] * np.abs(basis.phi_sensor))
    return np.median(np.stack(per_pass), axis=0)


def _anti_node(
    candidates: list[SensorSpec], basis: ModalBasis, k: int, layout: BridgeLayout, support: str
) -> int:
    """The candidate where mode k's horizontal shape peaks: on ``support``'s column, or (M1, no
    support) at any, ties (the deck sways as one) going to the support nearest mid-deck."""
    mid = 0.5 * (layout.supports[0].x_m + layout.supports[-1].x_m)
    shape = np.abs(basis.phi_sensor[:, k])
    idx = [i for i, c in enumerate(candidates) if not support or c.support == support]
    top = max(shape[i] for i in idx)
    near = [i for i in idx if shape[i] >= top * (1 - TIE)]
    return min(
        near, key=lambda i: (abs(layout.support(candidates[i].support).x_m - mid), -candidates[i].height_m)
    )


def _slope(report: SupportModes, mode: str, support: str) -> tuple[float, str]:
    """∂f/∂d (Hz/m) of ``mode`` for ``support``'s scour; M1: for the support it feels most."""
    sens = report.sensitivity_percent_per_m
    if not support:
        support = min(sens, key=lambda s: sens[s][mode])
    return report.modes[mode] * sens[support][mode] / 100.0, support
