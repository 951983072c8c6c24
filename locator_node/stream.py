"""A traffic stream's free-vibration windows, found live from the sensors' own episodes.

The locator of a stream is told nothing about vehicles: each sensor reports its loud episodes and
how far they are all told (``through_index``, ``sensor_nodes.impulses``). ``StreamWindows`` keeps
the last minutes of every sensor's samples and episodes, fuses the episodes into deck events and
windows (``locator_node.occupancy``) up to the point every sensor has told, and hands each window
out once it is final: **used** (no event started within its mode's length, and every sensor's
samples cover it) or **cut** (an event started within it: reported, never used). A window still
open at the edge of what is told waits. Pure: no rclpy; the same blocks and episodes give the same
windows in any arrival order within a sensor.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from locator_node.buffer import SensorBuffer, WindowError
from locator_node.identify import ModalEstimate
from locator_node.occupancy import MAX_CROSSING_S, WINDOW_S, Window, deck_events, windows
from msgs_schema.records import Episode

ENTRY_SENSOR, EXIT_SENSOR = "S1", "S3"
"""The sensors at the deck's entry-end (LHS) and exit-end (RHS) abutments: traffic runs S1 → S3."""
EPISODE_HORIZON_S = 300.0
"""Episodes kept behind what is told: several times the longest crossing, so the count of
vehicles on the deck is rebuilt from a long enough record (a quiet spell > MAX_CROSSING_S resets it)."""
SAMPLE_MARGIN_S = 2.0
"""Samples kept before the oldest window still to be handed out."""
STREAM_FALSE_ALARM_RATE = 1e-6
STREAM_PERSIST = 2
"""A stream's alarm (the graph's defaults for ``traffic:`` scenarios, as for a site's): a stream
decides ~60 M1 windows an hour (120 vehicles/h), half a million a year, so the pass scenarios'
1e-3 per window would alarm ~500 times a year on a healthy bridge; and a window can be spoilt by
a vehicle no sensor heard (a car's ring under the noise: 1 % of cars at 1 µg/√Hz, docs/traffic),
whose mass drops every mode at once. Two windows in a row beyond the 1e-6 threshold (each at
1e-3) cost a minute of delay and no sensitivity. The CI's healthy two hours at persist 1 alarmed
once: window 799, M1 −0.74 % and M4 −2.15 % (a mass near the LHS abutment), the next M1 window
clean."""


@dataclass(frozen=True)
class StreamWindow:
    """A final window of one mode: used (samples per sensor) or cut (why)."""

    mode: str
    start_index: int
    n: int
    used: bool
    samples: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    """Per sensor, samples [start_index, start_index + n) (used windows only)."""
    problems: list[str] = field(default_factory=list)
    """Per sensor, why its samples are missing or unusable (a used window may still have some)."""
    cut_at_s: float | None = None


class StreamWindows:
    """Samples and episodes in, final windows out (``take``), counted per mode."""

    def __init__(
        self,
        sensors: tuple[str, ...],
        lengths_s: Mapping[str, float] | None = None,
        stuck_samples: int = 50,
    ) -> None:
        if ENTRY_SENSOR not in sensors or EXIT_SENSOR not in sensors:
            raise ValueError(f"a stream's windows need the deck-end sensors {ENTRY_SENSOR} and {EXIT_SENSOR}")
        self.sensors = sensors
        self.lengths = dict(lengths_s or WINDOW_S)
        self.stuck_samples = stuck_samples
        self.fs: float | None = None
        self.buffers: dict[str, SensorBuffer] = {}
        self.episodes: dict[str, list[Episode]] = {s: [] for s in sensors}
        self.through: dict[str, int] = {}
        self.done: set[tuple[str, int]] = set()
        self._waiting: list[Window] = []
        """Final used windows whose samples have not all come yet, in time order."""
        self.used: dict[str, int] = {m: 0 for m in self.lengths}
        self.cut: dict[str, int] = {m: 0 for m in self.lengths}
        self.notes: list[str] = []

    # -- inputs -------------------------------------------------------------------------
    def _rate(self, rate_hz: float) -> float:
        if self.fs is None:
            self.fs = float(rate_hz)
        elif abs(rate_hz - self.fs) > 1e-9 * self.fs:
            raise ValueError(f"sample rate {rate_hz} Hz, the stream's is {self.fs} Hz")
        return self.fs

    def add_block(self, sensor: str, first_index: int, samples: NDArray[np.float64], rate_hz: float) -> None:
        fs = self._rate(rate_hz)
        buf = self.buffers.get(sensor)
        if buf is None:
            buf = self.buffers[sensor] = SensorBuffer(fs, self.stuck_samples)
        n_notes, n_problems = len(buf.notes), len(buf.problems)
        buf.add(first_index, samples)
        self.notes += [f"{sensor}: {n}" for n in buf.notes[n_notes:]]
        # A stream's buffer lives for hours: what a pass's buffer would keep as a verdict (a
        # duplicate that differs; the first copy is kept) is said once here instead.
        self.notes += [f"{sensor}: {p}" for p in buf.problems[n_problems:]]
        buf.problems.clear()

    def add_episodes(self, sensor: str, through_index: int, episodes: list[Episode], rate_hz: float) -> None:
        self._rate(rate_hz)
        self.episodes.setdefault(sensor, []).extend(episodes)
        self.through[sensor] = max(self.through.get(sensor, 0), int(through_index))

    # -- outputs ------------------------------------------------------------------------
    def told_s(self, online: tuple[str, ...] | list[str]) -> float | None:
        """Up to when every online sensor has told its episodes (None: not all have yet)."""
        if self.fs is None or any(s not in self.through for s in online):
            return None
        return min(self.through[s] for s in online) / self.fs

    def take(self, online: tuple[str, ...] | list[str]) -> list[StreamWindow]:
        """Every window that became final since the last call, in time order; the samples and
        episodes no window can need any more are forgotten."""
        told = self.told_s(online)
        if told is None or self.fs is None or ENTRY_SENSOR not in online or EXIT_SENSOR not in online:
            return []
        fs = self.fs
        eps = {s: self.episodes[s] for s in online if s in self.episodes}
        events = deck_events(eps, fs, ENTRY_SENSOR, EXIT_SENSOR)
        out: list[StreamWindow] = []
        for w in windows(events, told, self.lengths, MAX_CROSSING_S):
            key = (w.mode, round(w.start_s * fs))
            if key in self.done or w.start_s < told - EPISODE_HORIZON_S / 2:
                continue  # handed out already, or older than the record it was judged on
            if not w.used and w.cut_at_s is not None and w.cut_at_s >= told - 1e-9:
                continue  # still open at the edge of what is told
            self.done.add(key)
            if w.used:
                self._waiting.append(w)
            else:
                self.cut[w.mode] += 1
                out.append(StreamWindow(w.mode, key[1], round(w.length_s * fs), False, cut_at_s=w.cut_at_s))
        self._waiting.sort(key=lambda w: w.start_s)
        still: list[Window] = []
        for w in self._waiting:
            start, n = round(w.start_s * fs), round(w.length_s * fs)
            if any(s in self.buffers and self.buffers[s].end_index < start + n for s in online):
                still.append(w)
                continue
            samples: dict[str, NDArray[np.float64]] = {}
            problems: list[str] = []
            for s in self.sensors:
                buf = self.buffers.get(s)
                if buf is None or s not in online:
                    problems.append(f"{s}: {'no data' if buf is None else 'offline'}")
                    continue
                try:
                    samples[s] = buf.window(start, n)
                except WindowError as exc:
                    problems.append(f"{s}: {exc}")
            self.used[w.mode] += 1
            out.append(StreamWindow(w.mode, start, n, True, samples, problems))
        self._waiting = still
        out.sort(key=lambda w: (w.start_index, w.mode))
        self._forget(told)
        return out

    def _forget(self, told_s: float) -> None:
        assert self.fs is not None
        fs = self.fs
        # A window still open starts after told − its length; a final one waits in _waiting.
        longest = max(self.lengths.values())
        oldest = min([told_s - longest, *(w.start_s for w in self._waiting)]) - SAMPLE_MARGIN_S
        keep_from = round(oldest * fs)
        for buf in self.buffers.values():
            for k in [k for k, b in buf.blocks.items() if k + b.size < keep_from]:
                del buf.blocks[k]
        horizon = round((told_s - EPISODE_HORIZON_S) * fs)
        for s, eps in self.episodes.items():
            if eps and eps[0].end_index < horizon:
                self.episodes[s] = [e for e in eps if e.end_index >= horizon]
        cutoff = round((told_s - EPISODE_HORIZON_S - max(self.lengths.values())) * fs)
        self.done = {k for k in self.done if k[1] >= cutoff}

    def per_hour(self, stream_s: float) -> dict[str, float]:
        """Used windows per hour of stream so far, per mode."""
        hours = max(stream_s, 1.0) / 3600.0
        return {m: self.used[m] / hours for m in self.lengths}


LOCAL_FRESH_S = 120.0
"""How old a local window's estimate may be to stand in for one its M1 window missed, s: a stream
brings a local window every half minute or so, and scour moves in hours, not minutes."""


def fill_from_recent(
    plan: Sequence[Any],
    found: list[ModalEstimate | None],
    recent: Mapping[tuple[str, str], tuple[float, ModalEstimate]],
    t_s: float,
    fresh_s: float = LOCAL_FRESH_S,
) -> tuple[list[ModalEstimate | None], list[str]]:
    """An M1 window's estimates (``found``, in ``plan`` order), each local mode it could not
    identify taken from that mode's latest local window (``recent``: (mode, sensor) → (its end, s;
    its estimate)) if at most ``fresh_s`` old. A missing local mode leaves its support unconstrained,
    and the inversion then put the pier's M1 drop at the LHS abutment in 3 of 92 alerts of a 2-hour
    stream (M4 unfound in those windows). Returns the estimates and what was filled ("M4@S1")."""
    out: list[ModalEstimate | None] = []
    filled: list[str] = []
    for m, est in zip(plan, found, strict=True):
        if m.support is not None and (est is None or not est.valid):  # a local mode
            got = recent.get((m.mode, m.sensor))
            if got is not None and 0.0 <= t_s - got[0] <= fresh_s:
                out.append(got[1])
                filled.append(f"{m.mode}@{m.sensor}")
                continue
        out.append(est)
    return out, filled


def remember_and_fill(
    plan: Sequence[Any],
    found: list[ModalEstimate | None],
    recent: dict[tuple[str, str], tuple[float, ModalEstimate]],
    t_s: float,
) -> tuple[list[ModalEstimate | None], list[str]]:
    """An M1 window starting at ``t_s``: its valid local estimates kept in ``recent`` (each ends
    its own mode's window length in), then ``fill_from_recent``."""
    for m, est in zip(plan, found, strict=True):
        if m.support is not None and est is not None and est.valid:
            recent[(m.mode, m.sensor)] = (t_s + m.window_s, est)
    return fill_from_recent(plan, found, recent, t_s)


def track_local(
    locator: Any,
    mode: str,
    samples: Mapping[str, NDArray[np.float64]],
    fs: float,
    problems: list[str],
    t_end_s: float,
    recent: dict[tuple[str, str], tuple[float, ModalEstimate]],
) -> tuple[list[tuple[str, ModalEstimate, float]], list[str]]:
    """A local mode's own window (its sensors only, ending at ``t_end_s``): per sensor of the
    ``locator``'s plan that tracks ``mode``, (sensor, estimate, shift % against the learnt baseline
    where there is one, else the reference), and the problems of the sensors that gave no samples.
    Each valid estimate is kept in ``recent`` for the M1 windows that miss it."""
    ref = locator.learnt_hz or locator.reference_hz
    found: dict[str, float] = {}
    out: list[tuple[str, ModalEstimate, float]] = []
    bad: list[str] = []
    for m in locator.plan:
        if m.mode != mode:
            continue
        if m.sensor not in samples:
            bad += [p for p in problems if p.startswith(m.sensor)]
            continue
        est = locator.identify(m, samples[m.sensor], fs, found)
        if est is None:
            continue
        if est.valid:
            recent[(mode, m.sensor)] = (t_end_s, est)
        shift = 100.0 * (est.frequency_hz / ref[mode] - 1.0) if mode in ref else 0.0
        out.append((m.sensor, est, shift))
    return out, bad


class StreamFeed:
    """A stream's side of the locator node: its windows, the stream's time origin (sim time of
    sample 0, from the first block's stamp), the windows reported so far (each one's number on
    /scour/modes) and every local mode's latest estimate. Blocks and episodes in, notes out."""

    def __init__(self, sensors: tuple[str, ...], stuck_samples: int) -> None:
        self.windows = StreamWindows(sensors, stuck_samples=stuck_samples)
        self.t0: float | None = None
        self.reports = 0
        self.recent: dict[tuple[str, str], tuple[float, ModalEstimate]] = {}
        """(mode, sensor) → (end of its latest local window, s; its estimate)."""

    def add_block(
        self, sensor: str, first_index: int, samples: NDArray[np.float64], fs: float, stamp_s: float
    ) -> tuple[bool, list[str]]:
        """(whether the block was taken, the notes it gave)."""
        if self.t0 is None:
            self.t0 = stamp_s - first_index / fs
        n_notes = len(self.windows.notes)
        try:
            self.windows.add_block(sensor, first_index, samples, fs)
        except ValueError as exc:
            return False, [f"{sensor}: block not used: {exc}"]
        return True, [f"stream: {note}" for note in self.windows.notes[n_notes:]]

    def add_episodes(self, sensor: str, through_index: int, episodes: list[Episode], fs: float) -> list[str]:
        try:
            self.windows.add_episodes(sensor, through_index, episodes, fs)
        except ValueError as exc:
            return [f"{sensor}: episodes not used: {exc}"]
        return []

    def take(self, online: Sequence[str]) -> list[tuple[int, StreamWindow, str]]:
        """Every window that became final, numbered, with why a cut one was not used ("")."""
        fs = self.windows.fs or 1000.0
        out = []
        for w in self.windows.take(list(online)):
            cut = ""
            if not w.used:
                s = (w.cut_at_s or 0.0) - w.start_index / fs
                cut = f"{w.mode} window cut {s:.2f} s in (a vehicle came on; it needs {w.n / fs:g} s)"
            out.append((self.reports, w, cut))
            self.reports += 1
        return out
