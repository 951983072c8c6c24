"""What every reader hands on: named channels of accelerations in m/s², each on its own uniform
time base (one or more contiguous segments), with the checks every format shares: units, NaNs,
a uniform sample interval."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from scourwatch.recordings.errors import RecordingError

G = 9.80665
"""Standard gravity, m/s² (1 g)."""
UNITS: dict[str, float] = {"m/s2": 1.0, "m/s^2": 1.0, "m/s²": 1.0, "g": G, "mg": 1e-3 * G}
"""Accepted unit names → m/s² per unit."""
UNIT_CHOICES = ("g", "m/s2", "mg")
INTERVAL_TOLERANCE = 0.01
"""A sample interval may differ from the nominal by this fraction (stamps written with few digits);
beyond it the rate changed (refused) or, at a whole number of intervals, samples are missing (a gap)."""


@dataclass(frozen=True)
class Segment:
    """Contiguous samples: the first one's time and the accelerations, m/s²."""

    start_s: float
    values: NDArray[np.float64]


@dataclass(frozen=True)
class Channel:
    """One recorded channel, its samples already in m/s²."""

    name: str
    source: str
    """The file it came from."""
    rate_hz: float
    unit: str
    """The unit it was recorded in."""
    segments: tuple[Segment, ...]
    absolute: bool = False
    """start_s is UNIX time (the file gave a date), else seconds from the recording's own zero."""
    notes: tuple[str, ...] = field(default=())
    """What the reader noticed and kept (gaps)."""

    @property
    def n_samples(self) -> int:
        return sum(s.values.size for s in self.segments)


def unit_scale(unit: str, where: str) -> float:
    """m/s² per ``unit``; an unknown unit is refused naming where it was given."""
    scale = UNITS.get(unit.strip().lower().replace(" ", ""))
    if scale is None:
        raise RecordingError(f"{where}: unknown units {unit!r} (known: {', '.join(UNIT_CHOICES)})")
    return scale


def choose_unit(given: str | None, stated: str | None, where: str) -> str:
    """The ``--units`` flag wins; else the unit the file states; neither: refused."""
    unit = given or (stated.strip() if stated and stated.strip() else None)
    if unit is None:
        raise RecordingError(f"{where}: the file states no units: give --units {'|'.join(UNIT_CHOICES)}")
    unit_scale(unit, where)
    return unit


def finite(
    values: NDArray[np.float64],
    where: str,
    start_s: float,
    rate_hz: float,
    first: int = 0,
    absolute: bool = False,
) -> None:
    """Refuse a NaN or infinite sample, naming its index and time."""
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        k = int(bad[0])
        raise RecordingError(
            f"{where}: sample {first + k} (t = {time_text(start_s + k / rate_hz, absolute)})"
            f" is {float(values[k])} ({bad.size} such samples): fill or cut them before importing"
        )


def time_text(t: float, absolute: bool) -> str:
    """A time for a message: UTC date and time when the file gave a date, else seconds."""
    if not absolute:
        return f"{t:.6f} s"
    from datetime import UTC, datetime

    return datetime.fromtimestamp(t, tz=UTC).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def split_uniform(t: NDArray[np.float64], where: str) -> tuple[float, list[tuple[int, int]]]:
    """A time column → (its rate, Hz; [start, stop) row ranges of contiguous samples).

    The nominal interval is the median; an interval that is a whole number (≥ 2) of it is a gap
    between segments; any other change of interval, or time not increasing, is refused naming the row.
    """
    if t.size < 2:
        raise RecordingError(f"{where}: {t.size} sample(s): too short to have a rate")
    dt = np.diff(t)
    back = np.flatnonzero(dt <= 0)
    if back.size:
        k = int(back[0]) + 1
        what = "repeats" if dt[k - 1] == 0 else "goes back"
        raise RecordingError(f"{where}: sample {k}: time {what} ({t[k - 1]!r} → {t[k]!r} s)")
    step = float(np.median(dt))
    ratio = dt / step
    whole = np.rint(ratio)
    off = np.abs(ratio - whole) > INTERVAL_TOLERANCE
    if off.any() or (whole < 1).any():
        k = int(np.flatnonzero(off | (whole < 1))[0]) + 1
        raise RecordingError(
            f"{where}: sample {k} (t = {t[k]:.6f} s): the interval changes from {step:.6g} s to"
            f" {dt[k - 1]:.6g} s (mixed rates: one recording, one rate)"
        )
    cuts = [0, *(np.flatnonzero(whole > 1) + 1).tolist(), t.size]
    segments = list(itertools.pairwise(cuts))
    # The rate from the whole span, not one interval (stamps may be written with few digits).
    n_steps = float(whole.sum())
    return round_rate(n_steps / float(t[-1] - t[0])), segments


def round_rate(rate_hz: float) -> float:
    """A rate measured from stamps, snapped to a round value when within 1e-6 of one."""
    for digits in (0, 1, 2, 3):
        r = round(rate_hz, digits)
        if r > 0 and math.isclose(r, rate_hz, rel_tol=1e-6):
            return r
    return rate_hz


def gap_notes(name: str, segments: tuple[Segment, ...], rate_hz: float) -> tuple[str, ...]:
    """One line per gap between a channel's segments."""
    out = []
    for a, b in itertools.pairwise(segments):
        end = a.start_s + a.values.size / rate_hz
        missing = round((b.start_s - end) * rate_hz)
        out.append(f"{name}: gap of {missing} samples ({missing / rate_hz:.3f} s) at t = {end:.3f} s")
    return tuple(out)
