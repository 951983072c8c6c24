"""A test that needs what this machine may lack (root, namespaces, a tmpfs, ``ss``): skipped with
the reason by hand, but under CI (``CI`` set, as `.ci/run` runs) it fails instead — a CI run that
is not root must not go green without the tests it could not run."""

from __future__ import annotations

import os

import pytest


def require(missing: str | None) -> None:
    """``missing``: why the test cannot run here (None: it can)."""
    if missing is None:
        return
    if os.environ.get("CI", "").lower() not in ("", "0", "false", "no"):
        pytest.fail(f"cannot run under CI: {missing}", pytrace=False)
    pytest.skip(missing)
