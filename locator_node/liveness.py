"""Which sensors are alive: heard, silent, offline, back; and when the node itself was stalled.

Pure (no ROS): the locator node tells it each block's arrival and ticks it once a second with the
monotonic clock; it answers which sensors the decisions wait for and what to say in the log.
"""

from __future__ import annotations

from collections.abc import Callable, Container

__all__ = ["NEVER_HEARD_S", "OFFLINE_LEAD_S", "STALL_S", "Liveness"]

NEVER_HEARD_S = 10.0
"""A sensor never heard from is offline this long after the first block from any sensor."""
STALL_S = 2.0
"""The 1 s status timer this late means the node itself was stalled, not its inputs silent."""
OFFLINE_LEAD_S = 2.0
"""A silent sensor is offline only once another's data is this much signal ahead of its own."""


class Liveness:
    def __init__(self, sensors: tuple[str, ...] | list[str], offline_after_s: float, now: float) -> None:
        self.sensors = tuple(sensors)
        self.offline_after_s = offline_after_s
        self.last_wall: dict[str, float] = {}
        """Sensor → monotonic time its last block arrived."""
        self.first_wall: dict[str, float] = {}
        """Sensor → monotonic time its first block arrived in this life."""
        self.newest: dict[str, tuple[int, int, float]] = {}
        """Sensor → (pass, end sample index, sample rate) of its newest block: how far its data has got."""
        self.offline: set[str] = set()
        self.last_tick = now
        self.resumed = 0.0
        """Monotonic time the node last came out of a stall (its timer late by > STALL_S)."""

    def heard(self, sensor: str, pass_id: int, end_index: int, fs: float, now: float) -> str | None:
        """A block of ``sensor`` arrived; the note to log if it was offline."""
        self.last_wall[sensor] = now
        self.first_wall.setdefault(sensor, now)
        end = (pass_id, end_index, fs)
        if sensor not in self.newest or end[:2] > self.newest[sensor][:2]:
            self.newest[sensor] = end
        if sensor in self.offline:
            self.offline.discard(sensor)
            return f"{sensor} back online"
        return None

    def clock(self, now: float) -> None:
        """The once-a-second tick. Late by more than STALL_S, this node was stalled (the decision
        thread held the interpreter, or the machine is loaded): its inputs have been waiting in
        the queues, not missing. Silence counts from now, so no sensor is timed out and no pass
        cut short for the node's own delay."""
        if now - self.last_tick > STALL_S:
            self.resumed = now
        self.last_tick = now

    def since(self, t: float, now: float) -> float:
        """Seconds since monotonic time ``t``, not counting a stall of this node."""
        return now - max(t, self.resumed)

    def find_offline(self, now: float, skip: Container[str], online: Callable[[], list[str]]) -> list[str]:
        """A sensor silent while another one talks goes offline (``skip``: already offline for a
        better reason than silence); the notes to log, each naming ``online()`` as it then is."""
        notes: list[str] = []
        talking = [s for s, t in self.last_wall.items() if self.since(t, now) < self.offline_after_s]
        if not talking:
            return notes
        first = min(self.first_wall.values())
        for s in self.sensors:
            if s in skip:
                continue
            heard = s in self.last_wall
            # Never heard: since the first block from anyone, and at least NEVER_HEARD_S (a sensor
            # whose output waits for discovery to match must not be taken for a lost one).
            silent = self.since(self.last_wall[s], now) if heard else self.since(first, now)
            limit = self.offline_after_s if heard else max(self.offline_after_s, NEVER_HEARD_S)
            # Silence alone is not loss: while the node is busy deciding a pass, every sensor's
            # blocks wait in its queues, and the first one taken afterwards would make the rest
            # look silent. A heard sensor is lost only once another's data has moved on past its
            # own (by more than OFFLINE_LEAD_S of signal).
            if s not in self.offline and silent > limit and (not heard or self.left_behind(s, talking)):
                self.offline.add(s)
                age = f"no data for {silent:.1f} s" if heard else f"no data in {silent:.1f} s since start"
                notes.append(f"{s} offline ({age}); locating with {', '.join(online())}")
        return notes

    def online(self, refused: Container[str] = ()) -> list[str]:
        """Sensors the decisions wait for: all but those found offline or ``refused`` (never none)."""
        ok = [s for s in self.sensors if s not in refused]
        return [s for s in ok if s not in self.offline] or ok or list(self.sensors)

    def absent(self, refused: Container[str] = ()) -> dict[str, str]:
        """Why a sensor gives a pass no data, as its window's problem says."""
        out = {s: "offline" for s in self.sensors if s in self.offline}
        return out | {s: "untrusted" for s in self.sensors if s in refused}

    def left_behind(self, s: str, talking: list[str]) -> bool:
        """Some talking sensor's data is ahead of ``s``'s by more than OFFLINE_LEAD_S (pass, sample)."""
        if s not in self.newest:
            return True
        ps, ends, fs = self.newest[s]
        for o in talking:
            if o != s and o in self.newest:
                po, endo, _ = self.newest[o]
                lead = endo - ends if po == ps else endo  # into a later pass: its own samples there
                if po >= ps and lead > OFFLINE_LEAD_S * fs:
                    return True
        return False
