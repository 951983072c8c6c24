"""miniSEED recordings (``obspy``): one channel per trace id ``NET.STA.LOC.CHA``; several traces
of one id are segments of it, their gaps named, an overlap refused. miniSEED carries no units."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from scourwatch.recordings.channels import Channel, Segment, choose_unit, finite, gap_notes, unit_scale
from scourwatch.recordings.errors import RecordingError
from scourwatch.recordings.optional import need

OFF_GRID = 0.1
"""A trace may start this fraction of a sample off its channel's grid (digitiser time stamping)."""


def read(path: Path, units: str | None = None) -> list[Channel]:
    obspy = need("obspy", "miniSEED")
    try:
        stream = obspy.read(str(path), format="MSEED")
    except Exception as exc:  # obspy raises many types for a file that is not miniSEED
        raise RecordingError(f"{path}: not readable as miniSEED: {exc}") from None
    by_id: dict[str, list[Any]] = {}
    for tr in stream:
        by_id.setdefault(tr.id, []).append(tr)
    return [_channel(path, cid, traces, units) for cid, traces in by_id.items()]


def _channel(path: Path, cid: str, traces: list[Any], units: str | None) -> Channel:
    where = f"{path}: channel {cid!r}"
    unit = choose_unit(units, None, where)
    scale = unit_scale(unit, where)
    traces = sorted(traces, key=lambda tr: tr.stats.starttime.timestamp)
    rate = float(traces[0].stats.sampling_rate)
    segments: list[Segment] = []
    taken = 0  # samples of the channel before this trace
    for k, tr in enumerate(traces):
        if float(tr.stats.sampling_rate) != rate:
            raise RecordingError(
                f"{where}: trace {k} (from sample {taken}, {tr.stats.starttime}) is"
                f" {tr.stats.sampling_rate:g} Hz, the first {rate:g} Hz"
                " (mixed rates: one recording, one rate)"
            )
        start = float(tr.stats.starttime.timestamp)
        values = np.asarray(tr.data, dtype=np.float64) * scale
        finite(values, f"{where} trace {k}", start, rate, taken, absolute=True)
        taken += values.size
        if segments:
            prev = segments[-1]
            expected = prev.start_s + prev.values.size / rate
            lag = (start - expected) * rate  # samples after the previous trace's end
            if lag < -OFF_GRID:
                raise RecordingError(
                    f"{where}: trace {k} (sample {taken - values.size}, {tr.stats.starttime}) overlaps the"
                    f" one before by {-lag:.1f} samples: merge or cut the overlap"
                )
            if abs(lag - round(lag)) > OFF_GRID:
                raise RecordingError(
                    f"{where}: trace {k} (sample {taken - values.size}, {tr.stats.starttime}) starts"
                    f" {lag % 1:.2f} samples off the grid of the one before (not one clock)"
                )
            if round(lag) == 0:  # contiguous: one segment
                segments[-1] = Segment(prev.start_s, np.concatenate([prev.values, values]))
                continue
        segments.append(Segment(start, values))
    done = tuple(segments)
    return Channel(cid, str(path), rate, unit, done, True, gap_notes(cid, done, rate))
