"""Channels of one or more files → a recording of the bridge's sensors: each channel mapped to a
sensor (``--map`` or by name), one rate, one clock, every sample placed on one index grid."""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from scourwatch.recordings.channels import Channel, Segment, gap_notes
from scourwatch.recordings.errors import RecordingError

OFF_GRID = 0.1
"""A segment may start this fraction of a sample off the recording's grid."""


@dataclass(frozen=True)
class Recording:
    """The bridge's sensors' samples on one grid: sample ``i`` of every sensor is at t0 + i / rate."""

    fmt: str
    sources: tuple[str, ...]
    rate_hz: float
    t0_s: float
    """Time of sample 0: UNIX seconds when ``absolute``, else the files' own zero."""
    absolute: bool
    channels: dict[str, Channel]
    """Sensor → its channel, in the bridge's sensor order."""
    pieces: dict[str, tuple[tuple[int, NDArray[np.float64]], ...]]
    """Sensor → (first index, samples) of each contiguous run."""

    @property
    def n_samples(self) -> int:
        """The grid's length (first sample of any sensor to the last of any)."""
        return max(i + v.size for runs in self.pieces.values() for i, v in runs)

    @property
    def duration_s(self) -> float:
        return self.n_samples / self.rate_hz

    @property
    def notes(self) -> tuple[str, ...]:
        return tuple(n for c in self.channels.values() for n in c.notes)


def map_channels(
    channels: Sequence[Channel], sensors: Sequence[str], mapping: Mapping[str, str]
) -> dict[str, Channel]:
    """Sensor → channel: ``mapping`` (channel → sensor) first, then a channel named like a sensor."""
    names = {c.name: c for c in channels}
    for ch, s in mapping.items():
        if s not in sensors:
            raise RecordingError(f"--map {ch}={s}: {s} is not a sensor of the bridge ({', '.join(sensors)})")
        if ch not in names:
            raise RecordingError(f"--map {ch}={s}: no channel {ch!r} (channels: {', '.join(names)})")
    out: dict[str, Channel] = {}
    for c in channels:
        found = mapping.get(c.name) or _by_name(c.name, sensors)
        if found is None:
            raise RecordingError(
                f"{c.source}: channel {c.name!r} maps to no sensor of the bridge ({', '.join(sensors)}):"
                f" name it like one or give --map {c.name}=SENSOR"
            )
        if found in out:
            raise RecordingError(
                f"{c.source}: channels {out[found].name!r} and {c.name!r} both map to {found}"
            )
        out[found] = c
    missing = [s for s in sensors if s not in out]
    if missing:
        have = ", ".join(f"{s} ← {c.name}" for s, c in out.items()) or "none"
        raise RecordingError(f"no channel for sensor {missing[0]} of the bridge (mapped: {have})")
    return {s: out[s] for s in sensors}


def _by_name(name: str, sensors: Sequence[str]) -> str | None:
    """The sensor a channel is named after: its whole name, or one part of a ``NET.STA.LOC.CHA``
    or ``group_name`` style name; None when no sensor, or more than one, matches."""
    low = name.lower()
    exact = [s for s in sensors if s.lower() == low]
    if exact:
        return exact[0]
    parts = set(low.replace("_", ".").replace("-", ".").replace(" ", ".").split("."))
    hits = [s for s in sensors if s.lower() in parts]
    return hits[0] if len(hits) == 1 else None


def merge_files(channels: Sequence[Channel]) -> list[Channel]:
    """Channels of the same name from several files (a recording cut into files) → one channel."""
    by_name: dict[str, list[Channel]] = {}
    for c in channels:
        by_name.setdefault(c.name, []).append(c)
    out = []
    for name, parts in by_name.items():
        if len(parts) == 1:
            out.append(parts[0])
            continue
        first = parts[0]
        for p in parts[1:]:
            if p.rate_hz != first.rate_hz or p.absolute != first.absolute:
                raise RecordingError(
                    f"{p.source}: channel {name!r} is {p.rate_hz:g} Hz,"
                    f" in {first.source} {first.rate_hz:g} Hz"
                )
        segs = sorted(((s, p.source) for p in parts for s in p.segments), key=lambda x: x[0].start_s)
        for (a, src_a), (b, src_b) in itertools.pairwise(segs):
            end = a.start_s + a.values.size / first.rate_hz
            if b.start_s < end - OFF_GRID / first.rate_hz:
                raise RecordingError(
                    f"{src_b}: channel {name!r} at t = {b.start_s:.6f} s overlaps {src_a}'s samples"
                    f" (to {end:.6f} s)"
                )
        segments = _joined([s for s, _ in segs], first.rate_hz)
        notes = gap_notes(name, segments, first.rate_hz)
        sources = "+".join(dict.fromkeys(p.source for p in parts))
        out.append(Channel(name, sources, first.rate_hz, first.unit, segments, first.absolute, notes))
    return out


def _joined(segments: list[Segment], rate_hz: float) -> tuple[Segment, ...]:
    """Sorted segments, the contiguous ones (the next starts where one ends) made one."""
    out = [segments[0]]
    for seg in segments[1:]:
        prev = out[-1]
        lag = (seg.start_s - prev.start_s) * rate_hz - prev.values.size
        if abs(lag) <= OFF_GRID:
            out[-1] = Segment(prev.start_s, np.concatenate([prev.values, seg.values]))
        else:
            out.append(seg)
    return tuple(out)


def recording_of(
    fmt: str, channels: Sequence[Channel], sensors: Sequence[str], mapping: Mapping[str, str]
) -> Recording:
    """One recording of the bridge's sensors, or a one-line refusal of what does not fit."""
    if not channels:
        raise RecordingError("no channel in the files")
    mapped = map_channels(merge_files(channels), sensors, mapping)
    first = next(iter(mapped.values()))
    for s, c in mapped.items():
        if c.rate_hz != first.rate_hz:
            raise RecordingError(
                f"{c.source}: channel {c.name!r} ({s}) is {c.rate_hz:g} Hz, channel {first.name!r}"
                f" {first.rate_hz:g} Hz (mixed rates: one recording, one rate)"
            )
        if c.absolute != first.absolute:
            raise RecordingError(
                f"{c.source}: channel {c.name!r} has {'a date' if c.absolute else 'no date'}, channel"
                f" {first.name!r} {'a date' if first.absolute else 'none'} (not one clock)"
            )
    rate = first.rate_hz
    t0 = min(seg.start_s for c in mapped.values() for seg in c.segments)
    pieces = {s: tuple(_place(c, seg, t0, rate) for seg in c.segments) for s, c in mapped.items()}
    sources = tuple(dict.fromkeys(src for c in mapped.values() for src in c.source.split("+")))
    return Recording(fmt, sources, rate, t0, first.absolute, mapped, pieces)


def _place(c: Channel, seg: Segment, t0: float, rate: float) -> tuple[int, NDArray[np.float64]]:
    at = (seg.start_s - t0) * rate
    if abs(at - round(at)) > OFF_GRID:
        raise RecordingError(
            f"{c.source}: channel {c.name!r} starts {at % 1:.2f} samples off the other channels' grid"
            f" (t = {seg.start_s:.6f} s; not one clock)"
        )
    return round(at), seg.values
