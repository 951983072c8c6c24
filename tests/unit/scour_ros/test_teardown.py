"""A node's teardown is bounded: a middleware that never lets go does not keep the process alive."""

from __future__ import annotations

import subprocess
import sys
import time

SCRIPT = """
import sys, time
from scour_ros.runtime import bounded_teardown
bounded_teardown(lambda: time.sleep(3600) if sys.argv[1] == "hang" else None, 3, limit_s=0.5)
print("returned")
"""


def _run(mode: str) -> tuple[subprocess.CompletedProcess[str], float]:
    t0 = time.monotonic()
    p = subprocess.run([sys.executable, "-c", SCRIPT, mode], capture_output=True, text=True, timeout=60)
    return p, time.monotonic() - t0


def test_a_hung_teardown_ends_the_process_with_its_code_and_says_where():
    p, took = _run("hang")
    assert p.returncode == 3 and "returned" not in p.stdout
    assert "teardown did not return in 0.5 s" in p.stderr
    assert "<lambda>" in p.stderr  # the hung frame is in the stack dump
    assert took < 30


def test_a_teardown_that_returns_is_left_alone():
    p, _ = _run("fine")
    assert p.returncode == 0 and p.stdout.strip() == "returned" and p.stderr == ""
