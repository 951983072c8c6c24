"""UFF/UNV dataset 58 recordings (``pyuff``): one time-response dataset per channel, named by its
ID line 1 (else its response entity, node and direction), abscissa in seconds, units from the
ordinate's label."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from scourwatch.recordings.channels import (
    Channel,
    Segment,
    choose_unit,
    finite,
    gap_notes,
    round_rate,
    split_uniform,
    unit_scale,
)
from scourwatch.recordings.errors import RecordingError
from scourwatch.recordings.optional import need

TIME_RESPONSE = 1
"""Dataset 58's function type of a time history."""
SECONDS = ("s", "sec", "second", "seconds", "none", "")


def read(path: Path, units: str | None = None) -> list[Channel]:
    pyuff = need("pyuff", "UFF 58")
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # pyuff raises bare Exceptions for a malformed file
        raise RecordingError(f"{path}: not readable as UFF: {exc}") from None
    sets = [sets] if isinstance(sets, dict) else list(sets)
    sets = [s for s in sets if int(s.get("type", 0)) == 58]
    if not sets:
        raise RecordingError(f"{path}: no dataset 58 (function at a node) in the file")
    out: list[Channel] = []
    for k, ds in enumerate(sets):
        ch = _channel(path, k, ds, units)
        if any(c.name == ch.name for c in out):
            raise RecordingError(f"{path}: dataset {k}: a second channel named {ch.name!r}")
        out.append(ch)
    return out


def _name(ds: dict[str, Any], k: int) -> str:
    id1 = str(ds.get("id1", "")).strip()
    if id1 and id1.upper() != "NONE":
        return id1
    ent = str(ds.get("rsp_ent_name", "")).strip()
    return f"{ent if ent.upper() != 'NONE' else 'node'}{ds.get('rsp_node', k)}:{ds.get('rsp_dir', 0)}"


def _channel(path: Path, k: int, ds: dict[str, Any], units: str | None) -> Channel:
    name = _name(ds, k)
    where = f"{path}: dataset {k} channel {name!r}"
    if int(ds.get("func_type", TIME_RESPONSE)) != TIME_RESPONSE:
        raise RecordingError(f"{where}: function type {ds.get('func_type')} is not a time response (1)")
    if np.iscomplexobj(ds["data"]):
        raise RecordingError(f"{where}: complex ordinate (a spectrum, not a time history)")
    x_unit = str(ds.get("abscissa_axis_units_lab", "")).strip().lower()
    if x_unit not in SECONDS:
        raise RecordingError(f"{where}: abscissa in {x_unit!r}, not seconds")
    stated = str(ds.get("ordinate_axis_units_lab", "")).strip()
    unit = choose_unit(units, stated if stated.upper() != "NONE" else None, where)
    values = np.asarray(ds["data"], dtype=np.float64) * unit_scale(unit, where)
    if int(ds.get("abscissa_spacing", 0)) == 1 and float(ds.get("abscissa_inc", 0)) > 0:
        rate = round_rate(1.0 / float(ds["abscissa_inc"]))  # written with 6 digits
        starts, ranges = [float(ds.get("abscissa_min", 0.0))], [(0, values.size)]
    else:  # the abscissa given sample by sample: uniform, or with gaps
        t = np.asarray(ds["x"], dtype=np.float64)
        rate, ranges = split_uniform(t, where)
        starts = [float(t[a]) for a, _ in ranges]
    finite(values, where, starts[0], rate)
    segs = tuple(Segment(s, values[a:b]) for s, (a, b) in zip(starts, ranges, strict=True))
    return Channel(name, str(path), rate, unit, segs, False, gap_notes(name, segs, rate))
