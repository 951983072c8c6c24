"""Free-vibration windows assembled from sample blocks, with gap, duplicate and NaN checks."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray


class WindowError(ValueError):
    """The window cannot be used (a gap, a duplicate, a non-finite sample, too short)."""


@dataclass
class SensorBuffer:
    """Blocks of one sensor in one pass, keyed by their first sample index."""

    sample_rate_hz: float
    blocks: dict[int, NDArray[np.float64]] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)

    def add(self, first_index: int, samples: NDArray[np.float64]) -> None:
        if first_index in self.blocks:
            self.problems.append(f"duplicate block at sample {first_index}")
            return
        self.blocks[first_index] = np.asarray(samples, dtype=np.float64)

    @property
    def end_index(self) -> int:
        """One past the last sample received."""
        if not self.blocks:
            return 0
        k = max(self.blocks)
        return k + self.blocks[k].size

    def window(self, start: int, n: int) -> NDArray[np.float64]:
        """Samples [start, start + n); WindowError naming the first problem found."""
        if start < 0 or n <= 0:
            raise WindowError(f"bad window [{start}, {start + n})")
        out = np.empty(n)
        have = np.zeros(n, dtype=bool)
        for k, b in self.blocks.items():
            lo, hi = max(k, start), min(k + b.size, start + n)
            if lo < hi:
                out[lo - start : hi - start] = b[lo - k : hi - k]
                have[lo - start : hi - start] = True
        if not have.all():
            missing = int(np.flatnonzero(~have)[0]) + start
            raise WindowError(f"gap: sample {missing} missing in window [{start}, {start + n})")
        bad = np.flatnonzero(~np.isfinite(out))
        if bad.size:
            raise WindowError(f"non-finite sample {int(bad[0]) + start} in window [{start}, {start + n})")
        return out
