"""The formats ``scourwatch import`` reads: name → reader (each imported when asked)."""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from pathlib import Path

from scourwatch.recordings.channels import Channel
from scourwatch.recordings.errors import RecordingError

FORMATS = {"csv": "csv_file", "mseed": "mseed", "uff": "uff", "tdms": "tdms"}
"""Format → its reader module in this room."""


def read_channels(fmt: str, paths: Sequence[Path], units: str | None = None) -> list[Channel]:
    """Every channel of every file, read by ``fmt``'s reader."""
    if fmt not in FORMATS:
        raise RecordingError(f"unknown format {fmt!r} (known: {', '.join(FORMATS)})")
    reader = importlib.import_module(f"scourwatch.recordings.{FORMATS[fmt]}")
    out: list[Channel] = []
    for p in paths:
        if not Path(p).is_file():
            raise RecordingError(f"{p}: no such file")
        out += reader.read(Path(p), units)
    return out
