"""The importers' libraries are optional extras: a missing one is named with its install command."""

from __future__ import annotations

import importlib
from typing import Any

from scourwatch.recordings.errors import RecordingError

PACKAGES = {"obspy": "obspy", "pyuff": "pyuff", "nptdms": "npTDMS"}


def need(module: str, what: str) -> Any:
    """Import ``module`` or refuse with the command that installs it."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise RecordingError(
            f"reading {what} needs {PACKAGES.get(module, module)}: pip install -e '.[import]'"
            f" (or pip install {PACKAGES.get(module, module)})"
        ) from None
