"""The project's user errors: bad input a person can fix (a file, a parameter, a flag, a bag).

Every one is reported as one line naming what is wrong, never a traceback; ``scourwatch``'s
``main`` catches ``UserError`` once and exits 2. Each package's own error derives from it (and
from the built-in it always was, so existing handlers still catch it)."""

from __future__ import annotations

__all__ = ["UserError"]


class UserError(Exception):
    """Bad input from a user: one line, exit status 2."""
