"""The pass assembler: sensor blocks in, "this pass's window may start" out.

Pure (no ROS): the locator node feeds it the blocks and departures it hears and decides the
windows it hands back; the study runs the same rule on its offline passes. The rule: a pass's
window starts at the sensors' fused departure (``buffer.window_start``) over the departures
detected within ``departure_grace_s`` of the first one; with every expected sensor's departure in,
it needs no waiting and no clock (the same data gives the same window, live or replayed at any
rate); with one missing, it waits until every sensor's data is a further second past the grace.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from locator_node.buffer import SensorBuffer, WindowError, window_start

__all__ = ["PassAssembler", "PassState", "PassWindow"]


@dataclass
class PassState:
    buffers: dict[str, SensorBuffer] = field(default_factory=dict)
    departures: dict[str, tuple[int, int]] = field(default_factory=dict)
    """sensor → (departure sample index, index at which it was detected)."""
    t0: float = 0.0
    """Sim time of the pass's sample 0, s."""
    fs: float = 1000.0
    done: bool = False
    last_wall: float = 0.0
    """Monotonic time this pass last received a block."""
    second_departure: set[str] = field(default_factory=set)
    axle_departure_s: float | None = None
    """Pass-relative departure the axle detector reported (departure_source 'axle')."""


@dataclass(frozen=True)
class PassWindow:
    """A pass that is over for the assembler: its window (start, n samples) of every sensor that
    gave a usable one, and each problem of those that did not; or, with ``unusable``, why no
    window exists at all."""

    pass_id: int
    state: PassState
    start: int
    n: int
    windows: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    unusable: str = ""


class PassAssembler:
    """Every pass's buffers and departures, and the rule that says when its window may start."""

    def __init__(
        self,
        sensors: tuple[str, ...] | list[str],
        window_s: float,
        departure_grace_s: float,
        stuck_samples: int,
        departure_source: str = "accelerometers",
    ) -> None:
        self.sensors = tuple(sensors)
        self.window_s, self.grace_s = window_s, departure_grace_s
        self.stuck_samples, self.departure_source = stuck_samples, departure_source
        self.passes: dict[int, PassState] = {}
        self.latest_pass: dict[str, int] = {}
        self.departure_reports: dict[tuple[str, int], int] = {}
        """(sensor, pass) → departures heard on its event topic (diagnostics only)."""

    def state(self, pass_id: int) -> PassState:
        st = self.passes.get(pass_id)
        if st is None:
            st = self.passes[pass_id] = PassState()
        return st

    def add_block(
        self,
        sensor: str,
        pass_id: int,
        first_index: int,
        accel: NDArray[np.float64],
        stamp_s: float,
        fs: float,
        departure: tuple[int, int] | None,
        now: float,
    ) -> list[str] | None:
        """One block (and the departure carried in-band with it: in order with the sensor's
        samples, so no decision races it); the notes it gave (repairs, a second departure), or
        None when its pass is already decided (nothing to do)."""
        st = self.state(pass_id)
        st.last_wall = now
        if st.done:
            return None
        if sensor not in st.buffers:
            st.buffers[sensor] = SensorBuffer(fs, self.stuck_samples)
            if len(st.buffers) == 1:
                st.fs, st.t0 = fs, stamp_s - first_index / fs
        buf = st.buffers[sensor]
        n_notes = len(buf.notes)
        buf.add(first_index, accel, stamp_s)
        notes = [f"pass {pass_id}: {sensor}: {note}" for note in buf.notes[n_notes:]]
        if departure is not None:
            if sensor not in st.departures:
                st.departures[sensor] = departure
            elif departure[0] != st.departures[sensor][0] and sensor not in st.second_departure:
                st.second_departure.add(sensor)
                notes.append(
                    f"pass {pass_id}: {sensor}: second departure at sample {departure[0]} ignored "
                    f"(first at {st.departures[sensor][0]})"
                )
        self.latest_pass[sensor] = max(self.latest_pass.get(sensor, -1), pass_id)
        return notes

    def ready(self, pass_id: int, online: list[str], absent: Mapping[str, str]) -> list[PassWindow]:
        """After a block of ``pass_id``: each sensor's stream is in order, so once every online
        sensor has sent data of a newer pass, an older one is complete as it stands (whatever one
        fast sensor has moved on to); then ``pass_id`` itself if its window is in."""
        newest_everywhere = min(self.latest_pass.get(x, -1) for x in online)
        out = [
            w
            for pid, old in list(self.passes.items())
            if pid < newest_everywhere and not old.done
            if (w := self.take(pid, old, online, absent, final=True)) is not None
        ]
        st = self.passes.get(pass_id)
        if st is not None and (w := self.take(pass_id, st, online, absent)) is not None:
            out.append(w)
        return out

    def stale(
        self, idle_s: float, since: Callable[[float], float], online: list[str], absent: Mapping[str, str]
    ) -> list[PassWindow]:
        """Passes no block has reached for ``idle_s`` (``since``: seconds since a monotonic
        time): over as they stand (their last departure never seen, or their sensors gone)."""
        return [
            w
            for pid, st in list(self.passes.items())
            if not st.done and st.buffers and since(st.last_wall) > idle_s
            if (w := self.take(pid, st, online, absent, final=True)) is not None
        ]

    def take(
        self, pass_id: int, st: PassState, online: list[str], absent: Mapping[str, str], final: bool = False
    ) -> PassWindow | None:
        """The pass's window once it may start and every online sensor's data covers it
        (``final``: now, as it stands); None while it must still wait. ``absent``: why a sensor is
        missing (offline, untrusted; default "no data")."""
        if st.done:
            return None
        n = round(self.window_s * st.fs)
        ends = [st.buffers[x].end_index for x in online if x in st.buffers] or [0]
        start = self.window_start(st, online, ends, final)
        if start is None:
            if not final:
                return None
            st.done = True
            source = "the axle detector" if self.departure_source == "axle" else "any sensor"
            return PassWindow(pass_id, st, 0, 0, unusable=f"no departure detected by {source}")
        if not final and (any(x not in st.buffers for x in online) or min(ends) < start + n):
            return None
        st.done = True
        windows, problems = self._cut(st, start, n, absent)
        self._forget_before(pass_id - 2)
        return PassWindow(pass_id, st, start, n, windows, problems)

    def window_start(self, st: PassState, expected: list[str], ends: list[int], final: bool) -> int | None:
        """The sample the pass's window starts at, once it can be known (None: not yet, or never)."""
        if self.departure_source == "axle":
            return None if st.axle_departure_s is None else max(0, round(st.axle_departure_s * st.fs))
        if not st.departures:
            return None
        first_detected = min(d for _, d in st.departures.values())
        bound = first_detected + round(self.grace_s * st.fs)
        all_in = all(x in st.departures for x in expected)
        waited = all(x in st.buffers for x in expected) and min(ends) >= bound + round(st.fs)
        if not (all_in or waited or final):
            return None
        return window_start([i for i, d in st.departures.values() if d <= bound], st.fs)

    def drop_sensor(self, sensor: str) -> None:
        """A refused sensor: its data of every unfinished pass goes (the rest decide)."""
        for st in self.passes.values():
            if not st.done:
                st.buffers.pop(sensor, None)
                st.departures.pop(sensor, None)

    def count_departure_report(self, sensor: str, pass_id: int) -> int:
        """A departure heard on the event topic; how many of this sensor's for this pass so far."""
        key = (sensor, pass_id)
        self.departure_reports[key] = self.departure_reports.get(key, 0) + 1
        return self.departure_reports[key]

    def _cut(
        self, st: PassState, start: int, n: int, absent: Mapping[str, str]
    ) -> tuple[dict[str, NDArray[np.float64]], list[str]]:
        windows: dict[str, NDArray[np.float64]] = {}
        problems: list[str] = []
        for s in self.sensors:
            buf = st.buffers.get(s)
            if buf is None:
                problems.append(f"{s}: {absent.get(s, 'no data')}")
                continue
            if buf.problems:  # unrepairable (a clock jump, a duplicate that differs): not used
                problems += [f"{s}: {p}" for p in buf.problems]
                continue
            try:
                windows[s] = buf.window(start, n)
            except WindowError as exc:
                problems.append(f"{s}: {exc}")
        return windows, problems

    def _forget_before(self, pass_id: int) -> None:
        for pid in [k for k in self.passes if k < pass_id]:
            del self.passes[pid]
        for key in [k for k in self.departure_reports if k[1] < pass_id]:
            del self.departure_reports[key]
