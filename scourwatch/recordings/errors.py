"""The importers' one error: a recording that cannot be turned into a bag as it stands."""

from __future__ import annotations

from bridge_model.errors import UserError

__all__ = ["RecordingError"]


class RecordingError(UserError, ValueError):
    """A file, channel or sample the importer refuses: one line naming file, channel and sample."""
