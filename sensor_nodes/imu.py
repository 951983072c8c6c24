"""An accelerometer driver's ``sensor_msgs/Imu`` samples placed on the sensor's sample grid by their
header stamps — the hardware way in. Pure: no rclpy.

A driver publishes one sample per message at its own rate, stamped by its clock. The placer puts
sample ``i`` at index round((stamp − first stamp) · nominal rate), fills nothing, and names what a
real driver does wrong: a stamp that repeats or goes back (the sample is dropped), missing samples
(a gap: the index jumps), stamps off the grid, and a rate that drifts beyond its tolerance from the
nominal (measured over the last ``window_s``). Samples come out in blocks, cut at every gap.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

AXES = ("x", "y", "z")
OFF_GRID = 0.25
"""A stamp more than this fraction of a sample off its grid point is named (placed at the nearest)."""


@dataclass
class ImuBlock:
    first_index: int
    samples: NDArray[np.float64]
    stamp_s: float
    """Time of the first sample on the grid (first stamp + first_index / nominal rate)."""


@dataclass
class ImuPlacer:
    """Streaming: ``feed(stamp_s, value)`` per message, ``flush()`` at the end."""

    nominal_hz: float
    block_n: int
    tolerance: float = 0.01
    """Rate drift named beyond this fraction of the nominal."""
    window_s: float = 2.0
    problems: list[str] = field(default_factory=list)
    """What the placer noticed, in order (the node says each once and counts them)."""
    counts: dict[str, int] = field(
        default_factory=lambda: {"back": 0, "repeat": 0, "collide": 0, "gap": 0, "off_grid": 0}
    )
    t0: float | None = None
    next_index: int = 0
    measured_hz: float = math.nan
    drifting: bool = False
    _last: float = -math.inf
    _pending: list[float] = field(default_factory=list)
    _pending_first: int = 0
    _recent: deque[float] = field(default_factory=deque)

    def __post_init__(self) -> None:
        if not self.nominal_hz > 0 or self.block_n < 1:
            raise ValueError(
                f"nominal rate {self.nominal_hz} Hz and block of {self.block_n}: must be positive"
            )

    def feed(self, stamp_s: float, value: float) -> list[ImuBlock]:
        """One sample → the blocks it completes (none, one, or two across a gap)."""
        if not math.isfinite(stamp_s):
            return self._say("stamp", f"a stamp of {stamp_s}: sample dropped")
        if self.t0 is None:
            self.t0, self._pending_first, self.next_index = stamp_s, 0, 0
        if stamp_s <= self._last:
            kind = "repeat" if stamp_s == self._last else "back"
            what = "repeats" if kind == "repeat" else f"goes back {self._last - stamp_s:.6f} s"
            self.counts[kind] += 1
            return self._say(
                kind, f"stamp {stamp_s:.6f} s {what}: sample dropped ({self.counts[kind]} so far)"
            )
        self._last = stamp_s
        self._measure(stamp_s)
        at = (stamp_s - self.t0) * self.nominal_hz
        index = round(at)
        out: list[ImuBlock] = []
        if abs(at - index) > OFF_GRID:
            self.counts["off_grid"] += 1
            if self.counts["off_grid"] in (1, 10, 100, 1000):
                self.problems.append(
                    f"stamp {stamp_s:.6f} s is {at - index:+.2f} samples off the {self.nominal_hz:g} Hz grid"
                    f" ({self.counts['off_grid']} so far)"
                )
        if index < self.next_index:  # a faster clock: two samples on one grid point
            self.counts["collide"] += 1
            n = self.counts["collide"]
            return self._say(
                "collide", f"two samples at index {index} (stamp {stamp_s:.6f} s): one dropped ({n} so far)"
            )
        if index > self.next_index:
            self.counts["gap"] += 1
            missing = index - self.next_index
            self._say(
                "gap",
                f"gap of {missing} samples ({missing / self.nominal_hz:.3f} s) before stamp {stamp_s:.6f} s"
                f" ({self.counts['gap']} so far)",
            )
            out += self.flush()
            self._pending_first = index
        self._pending.append(float(value))
        self.next_index = index + 1
        if (
            len(self._pending) >= self.block_n
            or (self._pending_first + len(self._pending)) % self.block_n == 0
        ):
            out += self.flush()
        return out

    def flush(self) -> list[ImuBlock]:
        """The samples held so far as one block (none held: nothing)."""
        if not self._pending or self.t0 is None:
            self._pending_first = self.next_index
            return []
        block = ImuBlock(
            self._pending_first,
            np.asarray(self._pending, dtype=np.float64),
            self.t0 + self._pending_first / self.nominal_hz,
        )
        self._pending, self._pending_first = [], self.next_index
        return [block]

    def _measure(self, stamp_s: float) -> None:
        """The driver's rate over the last ``window_s``; a drift beyond tolerance named when it
        starts and when it ends."""
        self._recent.append(stamp_s)
        while self._recent and stamp_s - self._recent[0] > self.window_s:
            self._recent.popleft()
        if len(self._recent) < 3 or stamp_s - self._recent[0] < 0.5 * self.window_s:
            return
        self.measured_hz = (len(self._recent) - 1) / (self._recent[-1] - self._recent[0])
        off = self.measured_hz / self.nominal_hz - 1
        drifting = abs(off) > self.tolerance
        if drifting != self.drifting:
            self.drifting = drifting
            band = f"±{100 * self.tolerance:g} %"
            rate = f"{self.measured_hz:.2f} Hz"
            self.problems.append(
                f"driver rate {rate}, {100 * off:+.2f} % off the nominal {self.nominal_hz:g} Hz"
                f" (tolerance {band}) at stamp {stamp_s:.3f} s"
                if drifting
                else f"driver rate back within {band} ({rate}) at stamp {stamp_s:.3f} s"
            )

    def _say(self, kind: str, text: str) -> list[ImuBlock]:
        if self.counts.get(kind, 0) <= 1 or self.counts.get(kind, 0) in (10, 100, 1000, 10000):
            self.problems.append(text)
        return []


def acceleration_of(msg_accel: object, covariance: object, axis: str) -> float | None:
    """The bridge's longitudinal acceleration from an Imu message's ``linear_acceleration`` (None
    when the driver says it has none: covariance element 0 is −1, as sensor_msgs/Imu documents)."""
    cov = np.asarray(covariance, dtype=np.float64)
    if cov.size and cov[0] == -1.0:
        return None
    return float(getattr(msg_accel, axis))
