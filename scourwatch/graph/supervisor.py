"""Starts the node processes, restarts those that may come back, and stops them all in order."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Callable
from typing import Any

from msgs_schema.contract import EXIT_GRAPH_INCOMPLETE
from scourwatch.graph.nodes import NodeProcess


class Supervisor:
    """Starts the node processes and restarts those that may come back (the respawn policy of
    ros2/launch's process action): a sensor or the locator that dies returns after
    ``backoff_s`` × 2^attempt, at most ``max_restarts`` times, and so does a simulator whose readers
    never all appeared (it published nothing: ``EXIT_GRAPH_INCOMPLETE``); anything else failing
    fails the run."""

    def __init__(
        self, nodes: list[NodeProcess], env: dict[str, str], max_restarts: int, backoff_s: float,
        before_restart: Callable[[NodeProcess], None] | None = None,
    ):  # fmt: skip
        """``before_restart(node)``: called before a node is started again (``--secure``: moves it
        to a port of its own, ``placement.renew_profile``)."""
        self.nodes, self.env = nodes, env
        self.before_restart = before_restart
        self.max_restarts, self.backoff_s = max_restarts, backoff_s
        self.failed: list[str] = []
        self.why: dict[str, str] = {}
        """Each failed node's exit status and how it was stopped."""
        self.restarts: list[dict[str, Any]] = []
        self.t0 = time.monotonic()

    def start(self, ready: Any) -> None:
        """Start every node; ``ready(node)`` blocks until a node that must listen first does."""
        self.t0 = time.monotonic()
        for n in self.nodes:
            n.start(self.env)
            ready(n)

    def poll(self) -> list[str]:
        """Restart what is due, schedule restarts of what died; what happened, as log lines."""
        events = []
        now = time.monotonic()
        for n in self.nodes:
            rc = n.returncode
            if n.restart_at is not None and now >= n.restart_at:
                n.restart_at = None
                self._start_again(n)
            elif rc is not None and rc != 0 and n.restart_at is None and n.name not in self.failed:
                again = n.restartable or (n.name == "scour_sim" and rc == EXIT_GRAPH_INCOMPLETE)
                if again and n.restarts < self.max_restarts:
                    delay = self.backoff_s * 2**n.restarts
                    n.restarts += 1
                    n.restart_at = now + delay
                    self.restarts.append(
                        {"node": n.name, "exit": rc, "attempt": n.restarts, "backoff_s": delay,
                         "t_s": round(now - self.t0, 3)}
                    )  # fmt: skip
                    events.append(
                        f"{n.name} exited with status {rc}; "
                        f"restart {n.restarts}/{self.max_restarts} in {delay:g} s"
                    )
                else:
                    self._fail(n)
        return events

    def renew(self, n: NodeProcess) -> None:
        """Stop ``n`` and start it again as the same first life (it never came up, so it published
        nothing: the new participant only renews its links)."""
        stop_nodes([n])
        n.stopped = ""
        self._start_again(n)

    def _start_again(self, n: NodeProcess) -> None:
        if self.before_restart is not None:
            self.before_restart(n)
        n.start(self.env)

    def _fail(self, n: NodeProcess) -> None:
        self.failed.append(n.name)
        last = n.tail(1)
        self.why[n.name] = (
            f"exit {n.returncode}"
            + (f"; stopped by {n.stopped}" if n.stopped else "")
            + (f"; its last line: {last}" if last else "")
        )

    @property
    def locator_restarted(self) -> bool:
        return any(e["node"] == "scour_locator" for e in self.restarts)

    def stop(self, interrupted: bool) -> None:
        """Stop everything, the recorder last (so it holds what the others published); a node
        that then exits badly (not by our signal) is counted failed."""
        stop_nodes([n for n in self.nodes if n.name != "scour_record"])
        stop_nodes([n for n in self.nodes if n.name == "scour_record"])
        for n in self.nodes:
            if (
                n.returncode not in (0, None, -signal.SIGINT, 130)
                and n.name not in self.failed
                and not interrupted
            ):
                self._fail(n)
            if n.log:
                n.log.close()


def _ask_where(nodes: list[NodeProcess], settle_s: float = 0.5) -> None:
    """SIGUSR1 before a SIGKILL: every node writes its threads' stacks into its log
    (``faulthandler``, registered by ``spin_node``), so a hung exit leaves evidence of where."""
    for n in nodes:
        assert n.proc is not None
        try:
            n.proc.send_signal(signal.SIGUSR1)
        except ProcessLookupError:
            pass
    time.sleep(settle_s)


def stop_nodes(nodes: list[NodeProcess], grace_s: float = 12.0) -> None:
    """SIGINT, then SIGTERM, then SIGKILL. The grace covers a node's exit path: up to 5 s waiting
    for its last messages to be acknowledged (``ScourNode.goodbye``; all 5 s when a reader has
    crashed, as it stays matched until its lease ends), the interrupt's latency (≤ 0.5 s) and the
    teardown (measured 1.4–3.4 s for a sensor on 2 cores: 12 s leaves room on a slower machine).
    Each node keeps how long it took to go and what ended it (``stopped``), for the line that
    reports a failed node."""
    alive = [n for n in nodes if n.proc is not None and n.proc.poll() is None]
    t0 = time.monotonic()
    for n in alive:
        assert n.proc is not None
        try:
            n.proc.send_signal(signal.SIGINT)
        except ProcessLookupError:
            pass
        n.stopped = "SIGINT"
    for sig, wait_s in ((signal.SIGTERM, grace_s), (signal.SIGKILL, 2.0)):
        deadline = time.monotonic() + wait_s
        while alive and time.monotonic() < deadline:
            for n in [n for n in alive if n.returncode is not None]:
                n.stopped += f" (exited in {time.monotonic() - t0:.1f} s)"
                alive.remove(n)
            time.sleep(0.05)
        if sig == signal.SIGKILL and alive:
            _ask_where(alive)
        for n in alive:
            assert n.proc is not None
            try:
                os.killpg(n.proc.pid, sig)
            except ProcessLookupError:
                pass
            n.stopped += f", {sig.name} after {time.monotonic() - t0:.1f} s"
    for n in alive:
        assert n.proc is not None
        try:
            n.proc.wait(timeout=2.0)
        except subprocess.TimeoutExpired:
            n.stopped += ", still running"
