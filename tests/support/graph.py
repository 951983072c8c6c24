"""The graph tests' shared helpers: a fresh domain per run, the environment, ``scourwatch run`` on
a test scenario, and acting when a node logs a line."""

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

from tests.support.domains import fresh_domain
from tests.support.paths import DATA

__all__ = ["DATA", "SCOURWATCH", "domain", "env", "run", "when_logged"]

SCOURWATCH = [sys.executable, "-m", "scourwatch"]


def domain() -> str:
    """A fresh ROS domain for each graph run, so concurrent runs never hear each other."""
    return fresh_domain()


def env() -> dict[str, str]:
    e = dict(os.environ)
    e["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return e


def when_logged(log: Path, text: str, action, timeout_s: float = 300.0) -> threading.Thread:
    """Run ``action`` (once) as soon as ``text`` appears in ``log``, from a background thread: how
    graph tests inject a fault at a given point of a running scenario."""

    def watch() -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if log.exists() and text in log.read_text(errors="replace"):
                action()
                return
            time.sleep(0.05)

    t = threading.Thread(target=watch, daemon=True)
    t.start()
    return t


def run(
    tmp_path: Path, scenario: str, *extra: str, timeout: float = 600, domain_id: str | None = None
) -> tuple[subprocess.CompletedProcess, list]:
    alerts = tmp_path / "alerts.json"
    cmd = [*SCOURWATCH, "run", "--scenario", str(DATA / scenario), "--alerts-json", str(alerts),
           "--domain-id", domain_id or domain(), "--log-dir", str(tmp_path / "logs"),
           "--stats-dir", str(tmp_path / "stats"), *extra]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env())
    data = json.loads(alerts.read_text()) if alerts.exists() else None
    return r, data
