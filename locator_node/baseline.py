"""Healthy baseline per (sensor, mode) and the alarm rule calibrated to a false-alarm rate.

Each healthy window gives a frequency f_j and its own σ_j (the identification's uncertainty, known
up to a common scale: a weakly excited pass gives a wide σ). The baseline keeps the weighted mean
μ = Σ f_j/σ_j² / Σ 1/σ_j² and the scale s² = Σ ((f_j − μ)/σ_j)² / (n − 1). A new window's score

    z = (f − μ) / (s · √(σ² + 1/Σ σ_j⁻²))

is then Student-t with n − 1 degrees of freedom on a healthy bridge (exactly, for Gaussian errors),
so thresholds follow from the target false-alarm rate instead of being set by hand. Methods with
no per-window σ (FFT peaks) use σ_j = 1 and the rule reduces to the classical prediction interval.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


def _physical(frequency_hz: float) -> bool:
    """A structural frequency (1 µHz–1 MHz): outside it a σ bounded relative to f could square to
    0 or inf (hypothesis found 1.7e-223 Hz)."""
    return math.isfinite(frequency_hz) and 1e-6 <= frequency_hz <= 1e6


def _bounded_sigma(frequency_hz: float, sigma_hz: float) -> float:
    """σ within [1e-9 f, f] so that 1/σ² stays finite; NaN (unknown) unless finite and positive."""
    if not (math.isfinite(sigma_hz) and sigma_hz > 0):
        return math.nan
    return min(max(float(sigma_hz), 1e-9 * frequency_hz), frequency_hz)


@dataclass(frozen=True)
class Score:
    z: float
    """Standardised shift; Student-t(dof) on a healthy bridge."""
    dof: int
    shift_percent: float
    sigma_percent: float
    """1σ of this shift as a % of the baseline mean (scale, window and mean uncertainty)."""


@dataclass
class Baseline:
    samples: dict[str, list[list[float]]] = field(default_factory=dict)
    """'S1/M4' → [[frequency Hz, σ Hz], …] of the healthy windows (σ NaN: unknown)."""
    model: dict[str, Any] | None = None
    """The model updated to this baseline (``locator_node.update.ModelUpdate.to_json``), once fitted."""
    compensation: dict[str, Any] | None = None
    """The temperature compensation trained with it (``compensate.Compensation.to_json``), if any."""

    @staticmethod
    def key(sensor: str, mode: str) -> str:
        return f"{sensor}/{mode}"

    def add(self, sensor: str, mode: str, frequency_hz: float, sigma_hz: float = math.nan) -> None:
        """Keep a healthy window's frequency (> 0, finite; anything else is ignored) and its σ
        (NaN unless finite and positive; floored at 1e-9 of the frequency so 1/σ² stays finite)."""
        if not _physical(frequency_hz):
            return
        self.samples.setdefault(self.key(sensor, mode), []).append(
            [float(frequency_hz), _bounded_sigma(frequency_hz, sigma_hz)]
        )

    def mean(self, sensor: str, mode: str) -> float | None:
        v = self.samples.get(self.key(sensor, mode))
        if not v:
            return None
        return self._stats(v, all(math.isfinite(s) and s > 0 for _, s in v))[0] if len(v) > 1 else v[0][0]

    def screen(self, sensor: str, mode: str, lo_factor: float, hi_factor: float) -> list[float]:
        """Drop the healthy windows outside [lo, hi] × their median frequency, returning them.

        Learning searches widely (the bridge is not the design model); a weakly excited window can
        then yield a neighbour's or a noise pole. The band later windows are searched in, centred
        on the median, is what a healthy window of this mode must fall in.
        """
        v = self.samples.get(self.key(sensor, mode), [])
        if len(v) < 3:
            return []
        med = float(sorted(f for f, _ in v)[len(v) // 2])
        keep = [x for x in v if lo_factor * med <= x[0] <= hi_factor * med]
        dropped = [x[0] for x in v if not lo_factor * med <= x[0] <= hi_factor * med]
        if len(keep) >= 2:
            self.samples[self.key(sensor, mode)] = keep
            return dropped
        return []

    def mean_sigma(self, sensor: str, mode: str) -> float:
        """1σ of the baseline mean, Hz (NaN with fewer than two windows)."""
        v = self.samples.get(self.key(sensor, mode), [])
        if len(v) < 2:
            return math.nan
        _, scale2, sw, _ = self._stats(v, all(math.isfinite(s) and s > 0 for _, s in v))
        return math.sqrt(scale2 / sw)

    def std(self, sensor: str, mode: str) -> float:
        """Plain sample standard deviation of the healthy frequencies, Hz (for reports)."""
        v = self.samples.get(self.key(sensor, mode), [])
        if len(v) < 2:
            return 0.0
        m = sum(f for f, _ in v) / len(v)
        return math.sqrt(sum((f - m) ** 2 for f, _ in v) / (len(v) - 1))

    def count(self, sensor: str, mode: str) -> int:
        return len(self.samples.get(self.key(sensor, mode), []))

    def _stats(self, v: list[list[float]], weighted: bool) -> tuple[float, float, float, int]:
        """μ, s², Σw and n over the healthy windows, outliers beyond 4 robust scales left out.

        A healthy window whose mode was barely excited can still come with an over-optimistic σ;
        one such window would inflate s and blind the alarm. Gaussian data lose nothing at 4σ.
        Below 8 windows a robust scale is too rough to clip by, so nothing is left out.
        """
        f = [x for x, _ in v]
        w = [1.0 / sg**2 for _, sg in v] if weighted else [1.0] * len(v)
        med = sorted(f)[len(f) // 2]
        r = [(fi - med) * math.sqrt(wi) for fi, wi in zip(f, w, strict=True)]
        mad = sorted(abs(x) for x in r)[len(r) // 2] * 1.4826
        keep = [i for i, x in enumerate(r) if len(r) < 8 or mad == 0 or abs(x) <= 4.0 * mad]
        if len(keep) < 2:
            keep = list(range(len(f)))
        sw = sum(w[i] for i in keep)
        mu = sum(w[i] * f[i] for i in keep) / sw
        scale2 = sum(w[i] * (f[i] - mu) ** 2 for i in keep) / (len(keep) - 1)
        return mu, scale2, sw, len(keep)

    def score(self, sensor: str, mode: str, frequency_hz: float, sigma_hz: float = math.nan) -> Score | None:
        """This window's standardised shift against the baseline (None: fewer than 2 healthy windows)."""
        v = self.samples.get(self.key(sensor, mode), [])
        if len(v) < 2 or not _physical(frequency_hz):
            return None
        sigma_hz = _bounded_sigma(frequency_hz, sigma_hz)
        weighted = all(math.isfinite(s) and s > 0 for _, s in v)
        if weighted and not (math.isfinite(sigma_hz) and sigma_hz > 0):
            return None  # the baseline is weighted; a window without its own σ cannot be scored
        mu, scale2, sw, n = self._stats(v, weighted)
        var_window = sigma_hz**2 if weighted else 1.0
        sd = math.sqrt(max(scale2, 1e-300) * (var_window + 1.0 / sw))
        return Score(
            z=(frequency_hz - mu) / sd,
            dof=n - 1,
            shift_percent=100.0 * (frequency_hz - mu) / mu,
            sigma_percent=100.0 * sd / mu,
        )

    def save(self, path: str | Path) -> None:
        """Atomically (a crash mid-write must not leave a torn baseline for the next life)."""
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp")
        data: dict[str, Any] = {"version": 3, "samples": self.samples}
        if self.model is not None:
            data["model"] = self.model
        if self.compensation is not None:
            data["compensation"] = self.compensation
        tmp.write_text(json.dumps(data, indent=1))
        tmp.replace(path)

    @classmethod
    def load(cls, path: str | Path) -> Baseline:
        try:
            data = json.loads(Path(path).read_text())
            samples: dict[str, list[list[float]]] = {}
            for k, v in data["samples"].items():
                # version 1 kept frequencies only
                samples[str(k)] = [
                    [float(x), math.nan] if not isinstance(x, list) else [float(x[0]), float(x[1])] for x in v
                ]
            model = data.get("model")
            if model is not None and not isinstance(model, dict):
                raise TypeError("model must be a mapping")
            compensation = data.get("compensation")
            if compensation is not None and not isinstance(compensation, dict):
                raise TypeError("compensation must be a mapping")
        except (OSError, ValueError, KeyError, TypeError, IndexError, AttributeError) as exc:
            raise ValueError(f"{path}: not a scourwatch baseline ({exc})") from None
        return cls(samples, model, compensation)


def threshold(false_alarm_rate: float, n_tests: int, dof: int, persist: int = 1) -> float:
    """One-sided z threshold so that a healthy window alarms with probability ``false_alarm_rate``.

    ``n_tests`` independent scores are watched (Šidák split); an alarm needs ``persist``
    consecutive windows beyond it, so each window may exceed with rate^(1/persist).
    """
    if not 1e-12 <= false_alarm_rate < 0.5:
        raise ValueError(f"false_alarm_rate = {false_alarm_rate}: must be in [1e-12, 0.5)")
    if n_tests < 1 or dof < 1 or persist < 1:
        raise ValueError("n_tests, dof and persist must be ≥ 1")
    per_window = false_alarm_rate ** (1.0 / persist)
    per_test = 1.0 - (1.0 - per_window) ** (1.0 / n_tests)
    import scipy.stats  # here, not at the top: `scourwatch`'s parser reads this package's names

    return float(-scipy.stats.t.ppf(per_test, dof))
