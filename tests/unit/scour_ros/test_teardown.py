"""A node's teardown is bounded: a middleware that never lets go does not keep the process alive,
and the launcher still reads the exit code the node meant."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

from scour_ros.runtime import teardown_code

SCRIPT = """
import ctypes, sys
from scour_ros.runtime import bounded_teardown
# rclpy's destroy_node hung inside C++ holding the GIL: a PyDLL call (libc sleep) does the same,
# so no Python thread (a threading.Timer) could act while it hangs.
hang = lambda: ctypes.PyDLL(None).sleep(3600)
bounded_teardown(hang if sys.argv[1] == "hang" else (lambda: None), 3, limit_s=0.5)
print("returned")
"""


def _run(mode: str) -> tuple[subprocess.CompletedProcess[str], float]:
    t0 = time.monotonic()
    p = subprocess.run([sys.executable, "-c", SCRIPT, mode], capture_output=True, text=True, timeout=60)
    return p, time.monotonic() - t0


def test_a_teardown_hung_holding_the_gil_ends_with_the_stacks_and_its_code_said():
    p, took = _run("hang")
    assert p.returncode == -signal.SIGKILL and "returned" not in p.stdout
    assert "teardown did not return in 0.8 s; leaving without it (exit code 3;" in p.stderr
    assert "<lambda>" in p.stderr  # the hung frame is in the stack dump
    assert teardown_code(p.returncode, p.stderr) == 3  # what the launcher reads
    assert took < 30


def test_a_teardown_that_returns_is_left_alone():
    p, _ = _run("fine")
    assert p.returncode == 0 and p.stdout.strip() == "returned" and p.stderr == ""


def test_only_the_watchdogs_own_kill_is_read_as_the_nodes_code():
    line = (
        "exit: the middleware's teardown did not return in 4.3 s; leaving without it"
        " (exit code 0; stacks above)"
    )
    assert teardown_code(-signal.SIGKILL, f"...\n{line}") == 0
    assert teardown_code(-signal.SIGKILL, "killed by the launcher, nothing said") == -signal.SIGKILL
    assert teardown_code(1, line) == 1 and teardown_code(None, line) is None
