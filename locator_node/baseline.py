"""Healthy baseline per (sensor, mode): mean and scatter of the frequencies of healthy passes."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class Baseline:
    samples: dict[str, list[float]] = field(default_factory=dict)
    """'S1/M4' → identified frequencies (Hz) of the healthy passes."""

    @staticmethod
    def key(sensor: str, mode: str) -> str:
        return f"{sensor}/{mode}"

    def add(self, sensor: str, mode: str, frequency_hz: float) -> None:
        if math.isfinite(frequency_hz):
            self.samples.setdefault(self.key(sensor, mode), []).append(float(frequency_hz))

    def mean(self, sensor: str, mode: str) -> float | None:
        v = self.samples.get(self.key(sensor, mode))
        return sum(v) / len(v) if v else None

    def std(self, sensor: str, mode: str) -> float:
        v = self.samples.get(self.key(sensor, mode), [])
        if len(v) < 2:
            return 0.0
        m = sum(v) / len(v)
        return math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1))

    def count(self, sensor: str, mode: str) -> int:
        return len(self.samples.get(self.key(sensor, mode), []))

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps({"version": 1, "samples": self.samples}, indent=1))

    @classmethod
    def load(cls, path: str | Path) -> Baseline:
        try:
            data = json.loads(Path(path).read_text())
            samples = {str(k): [float(x) for x in v] for k, v in data["samples"].items()}
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ValueError(f"{path}: not a scourwatch baseline ({exc})") from None
        return cls(samples)
