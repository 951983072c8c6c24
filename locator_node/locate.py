"""From free-vibration windows to modal estimates and a scour location.

Which local mode moved says where (paper §4.3): M4 at S1 → LHS abutment, M5 at S3 → RHS abutment,
M6 at S4 → pier. M1 (global sway) is tracked at every sensor and reported, but it moves for scour
anywhere, so it never decides the location.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from locator_node.baseline import Baseline
from locator_node.identify import ModeEstimate, fft_peak, identify_mode


@dataclass(frozen=True)
class TrackedMode:
    mode: str
    sensor: str
    support: str | None
    """The support whose scour this mode reveals (None: global, never decides the location)."""
    window_s: float
    """How much of the free vibration to fit: M1 rings 32 s, local modes die within ~1 s."""
    band: tuple[float, float]
    """Search band as factors of the reference frequency (scour only lowers frequencies)."""
    exclude: tuple[str, ...] = ()
    """Modes whose reference ± 3 % is left out of the band (a strong global neighbour)."""


PLAN: tuple[TrackedMode, ...] = (
    TrackedMode("M1", "S2", None, 32.0, (0.6, 1.1)),
    TrackedMode("M1", "S1", None, 32.0, (0.6, 1.1)),
    TrackedMode("M1", "S3", None, 32.0, (0.6, 1.1)),
    TrackedMode("M1", "S4", None, 32.0, (0.6, 1.1)),
    TrackedMode("M4", "S1", "lhs", 3.0, (0.55, 1.04), ("M3",)),
    TrackedMode("M5", "S3", "rhs", 3.0, (0.55, 1.04), ("M3",)),
    TrackedMode("M6", "S4", "pier", 3.0, (0.7, 1.04)),
)


@dataclass(frozen=True)
class LocatorConfig:
    baseline_passes: int = 3
    min_shift_percent: float = 1.5
    """A local mode must drop at least this much (and k_sigma scatters) to raise an alarm."""
    k_sigma: float = 5.0
    method: str = "pencil"
    """'pencil' (matrix pencil, default) or 'fft' (interpolated FFT peak, the comparison)."""

    def __post_init__(self) -> None:
        if self.baseline_passes < 1:
            raise ValueError(f"baseline_passes = {self.baseline_passes}: must be ≥ 1")
        if self.method not in ("pencil", "fft"):
            raise ValueError(f"method = {self.method!r}: choose pencil or fft")


@dataclass
class Estimate:
    mode: str
    sensor: str
    frequency_hz: float
    damping_ratio: float
    quality: float
    shift_percent: float
    valid: bool


@dataclass
class WindowResult:
    estimates: list[Estimate]
    learning: bool
    """True while the baseline is still being learnt (no alert can come from this window)."""
    supports: list[str] = field(default_factory=list)
    """Supports whose local mode moved beyond its threshold."""
    shifts_percent: dict[str, float] = field(default_factory=dict)
    confidence: float = 0.0
    sensors_used: list[str] = field(default_factory=list)

    @property
    def location(self) -> str:
        if not self.supports:
            return "none"
        return self.supports[0] if len(self.supports) == 1 else "several"


class Locator:
    """Holds the baseline; ``process`` turns one pass's windows into estimates and a decision."""

    def __init__(
        self,
        reference_hz: dict[str, float],
        config: LocatorConfig | None = None,
        baseline: Baseline | None = None,
        plan: tuple[TrackedMode, ...] = PLAN,
    ) -> None:
        missing = {m.mode for m in plan} - set(reference_hz)
        if missing or "M3" not in reference_hz:
            raise ValueError(
                f"reference frequencies missing for {sorted(missing | {'M3'} - set(reference_hz))}"
            )
        self.reference_hz = dict(reference_hz)
        self.config = config or LocatorConfig()
        self.baseline = baseline or Baseline()
        self.plan = plan

    def _reference(self, m: TrackedMode) -> float:
        mean = self.baseline.mean(m.sensor, m.mode)
        return mean if mean is not None else self.reference_hz[m.mode]

    def identify(self, m: TrackedMode, x: NDArray[np.float64], fs: float) -> ModeEstimate | None:
        n = min(x.size, round(m.window_s * fs))
        f0 = self._reference(m)
        band = (m.band[0] * f0, m.band[1] * f0)
        if self.config.method == "fft":
            return fft_peak(x[:n], fs, band)
        exclude = tuple((0.97 * self.reference_hz[e], 1.03 * self.reference_hz[e]) for e in m.exclude)
        return identify_mode(x[:n], fs, band, exclude)

    def learning(self) -> bool:
        return any(self.baseline.count(m.sensor, m.mode) < self.config.baseline_passes for m in self.plan)

    def process(self, windows: dict[str, NDArray[np.float64]], fs: float) -> WindowResult:
        """``windows``: sensor → free vibration from the departure on (≥ the longest window_s)."""
        learning = self.learning()
        estimates: list[Estimate] = []
        supports: list[str] = []
        shifts: dict[str, float] = {}
        margins: list[float] = []
        for m in self.plan:
            x = windows.get(m.sensor)
            est = self.identify(m, x, fs) if x is not None else None
            if est is None:
                estimates.append(
                    Estimate(m.mode, m.sensor, float("nan"), float("nan"), 0.0, float("nan"), False)
                )
                continue
            mean = self.baseline.mean(m.sensor, m.mode)
            shift = 100.0 * (est.frequency_hz - mean) / mean if (mean and not learning) else float("nan")
            estimates.append(
                Estimate(m.mode, m.sensor, est.frequency_hz, est.damping_ratio, est.quality, shift, True)
            )
            if learning or mean is None:
                continue
            if (m.mode == "M1" and m.sensor == "S2") or m.support is not None:
                shifts[m.mode] = shift
            if m.support is None:
                continue
            scatter = 100.0 * self.baseline.std(m.sensor, m.mode) / mean
            threshold = max(self.config.min_shift_percent, self.config.k_sigma * scatter)
            if shift < -threshold:
                supports.append(m.support)
                margins.append(-shift / threshold)
        if learning:
            for e in estimates:
                if e.valid:
                    self.baseline.add(e.sensor, e.mode, e.frequency_hz)
        used = sorted({e.sensor for e in estimates if e.valid})
        confidence = float(np.clip(1.0 - 1.0 / min(margins), 0.0, 1.0)) if margins else 0.0
        order = {"lhs": 0, "pier": 1, "rhs": 2}
        return WindowResult(
            estimates, learning, sorted(supports, key=order.__getitem__), shifts, confidence, used
        )
