"""NI TDMS recordings (``npTDMS``): one channel per sensor, its time base from the waveform
properties ``wf_increment`` (s) and ``wf_start_time`` (absolute) or ``wf_start_offset`` (s), its
units from ``unit_string``. A channel of time stamps is the file's clock, not a sensor: skipped."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from scourwatch.recordings.channels import Channel, Segment, choose_unit, finite, unit_scale
from scourwatch.recordings.errors import RecordingError
from scourwatch.recordings.optional import need


def read(path: Path, units: str | None = None) -> list[Channel]:
    nptdms = need("nptdms", "TDMS")
    try:
        tdms = nptdms.TdmsFile.read(str(path))
    except Exception as exc:  # npTDMS raises ValueError, KeyError, struct.error … on a bad file
        raise RecordingError(f"{path}: not readable as TDMS: {exc}") from None
    out: list[Channel] = []
    for group in tdms.groups():
        for ch in group.channels():
            data = ch[:]
            if np.issubdtype(data.dtype, np.datetime64):
                continue
            channel = _channel(path, f"{group.name}/{ch.name}", ch.name, data, dict(ch.properties), units)
            if any(c.name == channel.name for c in out):
                raise RecordingError(f"{path}: channel {ch.name!r} appears in two groups")
            out.append(channel)
    if not out:
        raise RecordingError(f"{path}: no channel of samples")
    return out


def _channel(
    path: Path, full: str, name: str, data: Any, props: dict[str, Any], units: str | None
) -> Channel:
    where = f"{path}: channel {full!r}"
    inc = props.get("wf_increment")
    if inc is None or not float(inc) > 0:
        raise RecordingError(f"{where}: no time base (wf_increment, the sample interval in s, is missing)")
    rate = 1.0 / float(inc)
    start = props.get("wf_start_time")
    if start is not None:
        t0 = float((np.datetime64(start, "ns") - np.datetime64(0, "ns")) / np.timedelta64(1, "s"))
        t0 += float(props.get("wf_start_offset", 0.0))
    else:
        t0 = float(props.get("wf_start_offset", 0.0))
    unit = choose_unit(units, props.get("unit_string"), where)
    try:
        values = np.asarray(data, dtype=np.float64) * unit_scale(unit, where)
    except (TypeError, ValueError):
        raise RecordingError(f"{where}: samples of type {data.dtype} are not numbers") from None
    finite(values, where, t0, rate, absolute=start is not None)
    return Channel(name, str(path), rate, unit, (Segment(t0, values),), start is not None)
