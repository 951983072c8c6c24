"""scourwatch: find where a bridge is losing foundation support to scour."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

__version__ = "0.1.0"


def lazy_exports(package: str, exports: dict[str, str]) -> tuple[list[str], Callable[[str], Any]]:
    """A room's public names (its ``__all__``) and its module ``__getattr__`` (PEP 562): each name
    is imported from its module on first use, so importing a room (or one of its modules) costs
    nothing more than it did, while ``from scourwatch.studies import run_study`` works."""

    def __getattr__(name: str) -> Any:
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{exports[name]}"), name)

    return sorted(exports), __getattr__
