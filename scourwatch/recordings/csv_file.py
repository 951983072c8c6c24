"""CSV recordings: a header row, a time column (``t`` in seconds, or ``time`` with ISO 8601 stamps),
one column per channel, optionally with its unit in the header (``S1 [g]``). Lines starting with
``#`` before the header are comments."""

from __future__ import annotations

import csv
import re
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from scourwatch.recordings.channels import (
    Channel,
    Segment,
    choose_unit,
    finite,
    gap_notes,
    split_uniform,
    unit_scale,
)
from scourwatch.recordings.errors import RecordingError

TIME_COLUMNS = ("t", "time", "timestamp", "time_s", "t_s")
_UNIT_IN_HEADER = re.compile(r"^(?P<name>.*?)\s*[\[(](?P<unit>[^\])]+)[\])]\s*$")


def read(path: Path, units: str | None = None) -> list[Channel]:
    header, rows, first_row = _rows(path)
    names = [h.strip() for h in header]
    time_col = next((i for i, n in enumerate(names) if _split_unit(n)[0].lower() in TIME_COLUMNS), None)
    if time_col is None:
        raise RecordingError(
            f"{path}: no time column (a column named 't' in seconds, or 'time' with ISO 8601 stamps;"
            f" the header has {', '.join(repr(n) for n in names)})"
        )
    if len(names) < 2:
        raise RecordingError(f"{path}: a time column and no channel")
    t, absolute = _times(path, [r[time_col] for r in rows], first_row)
    rate, ranges = split_uniform(t, f"{path}: time column {names[time_col]!r}")
    out = []
    for j, raw_name in enumerate(names):
        if j == time_col:
            continue
        name, stated = _split_unit(raw_name)
        where = f"{path}: channel {name!r}"
        unit = choose_unit(units, stated, where)
        values = _numbers(path, name, [r[j] for r in rows], first_row) * unit_scale(unit, where)
        finite(values, where, float(t[0]), rate, absolute=absolute)
        segments = tuple(Segment(float(t[a]), values[a:b]) for a, b in ranges)
        out.append(Channel(name, str(path), rate, unit, segments, absolute, gap_notes(name, segments, rate)))
    return out


def _rows(path: Path) -> tuple[list[str], list[list[str]], int]:
    """Header, data rows, and the file line number of the first data row (for messages)."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise RecordingError(f"{path}: cannot read: {exc}") from None
    lines = text.splitlines()
    skip = 0
    while skip < len(lines) and (not lines[skip].strip() or lines[skip].lstrip().startswith("#")):
        skip += 1
    if skip >= len(lines):
        raise RecordingError(f"{path}: empty (no header row)")
    delimiter = max((",", ";", "\t"), key=lines[skip].count)
    rows = [r for r in csv.reader(lines[skip:], delimiter=delimiter) if r]
    header, data = rows[0], rows[1:]
    for k, r in enumerate(data):
        if len(r) != len(header):
            raise RecordingError(
                f"{path}: line {skip + 2 + k}: {len(r)} fields, the header has {len(header)}"
            )
    return header, data, skip + 2


def _split_unit(name: str) -> tuple[str, str | None]:
    m = _UNIT_IN_HEADER.match(name)
    return (m["name"].strip(), m["unit"].strip()) if m else (name.strip(), None)


def _numbers(path: Path, name: str, cells: list[str], first_row: int) -> NDArray[np.float64]:
    try:
        return np.array(cells, dtype=np.float64)
    except ValueError:
        for k, c in enumerate(cells):
            try:
                float(c)
            except ValueError:
                raise RecordingError(
                    f"{path}: channel {name!r} line {first_row + k}: {c!r} is not a number"
                ) from None
        raise


def _times(path: Path, cells: list[str], first_row: int) -> tuple[NDArray[np.float64], bool]:
    """Seconds (relative), or ISO 8601 stamps → UNIX seconds (absolute)."""
    try:
        return np.array(cells, dtype=np.float64), False
    except ValueError:
        pass
    out = np.empty(len(cells))
    for k, c in enumerate(cells):
        try:
            stamp = datetime.fromisoformat(c.strip().replace("Z", "+00:00"))
        except ValueError:
            raise RecordingError(
                f"{path}: time line {first_row + k}: {c!r} is neither seconds nor an ISO 8601 stamp"
            ) from None
        if stamp.tzinfo is None:
            stamp = stamp.replace(tzinfo=UTC)  # a stamp without a zone is read as UTC
        out[k] = stamp.timestamp()
    return out, True
