"""The launcher's own small node and what it heard: alerts (verified), modal estimates, the clock,
the recorder's diagnostics, kept in a ``RunResult``."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from msgs_schema import contract, signing
from msgs_schema.records import Alert
from scour_ros.runtime import qos_profile
from scourwatch.graph.nodes import NodeProcess


@dataclass
class RunResult:
    alerts: list[Alert] = field(default_factory=list)
    windows: dict[int, dict[str, Any]] = field(default_factory=dict)
    failed: list[str] = field(default_factory=list)
    failed_why: dict[str, str] = field(default_factory=dict)
    """Each failed node's exit status and how it was stopped (SIGINT … exited in 6.1 s)."""
    interrupted: bool = False
    timed_out: bool = False
    wall_s: float = 0.0
    stats: dict[str, Any] = field(default_factory=dict)
    cpu_s: dict[str, float] = field(default_factory=dict)
    lost_passes: list[int] = field(default_factory=list)
    """Passes no locator life reported (their data went to one that died)."""
    recording_error: str = ""
    """What stopped the recorder early (its ERROR status on /diagnostics); '' if it did not."""
    restarts: list[dict[str, Any]] = field(default_factory=list)
    """One entry per restart: node, exit status, attempt, back-off, s since start."""
    first_block_wall: float | None = None
    """Monotonic time the first /clock message arrived (data started flowing)."""
    last_window_wall: float | None = None
    """Monotonic time the last pass's modal estimates arrived."""
    locator_counts: tuple[int, int] = (0, 0)
    """(passes reported, alerts published) of the locator's latest status on /diagnostics."""
    stream_status: dict[str, str] = field(default_factory=dict)
    """A stream's locator status (windows per hour, used and cut per mode, how far told)."""
    stream_told_s: float = -1.0
    stream_told_wall: float = 0.0
    """Monotonic time ``stream_told_s`` last moved."""
    decisions_pending: int = 0
    alerts_unheard: int = 0
    """Alerts the locator's status counts as published that never reached the run (it fails)."""
    untrusted: list[tuple[Alert, str]] = field(default_factory=list)
    """Alerts heard that were not signed by a trusted signer (and why): never counted as alerts."""


class Monitor:
    """The launcher's own small node: it hears alerts, modal estimates, the clock and the
    recorder's diagnostics, and keeps what it heard in a ``RunResult``."""

    def __init__(
        self, result: RunResult, on_alert: Any = None, on_event: Any = None, signers: Path | None = None
    ) -> None:
        import rclpy
        from rosgraph_msgs.msg import Clock
        from scour_msgs.msg import ModalEstimates, ScourAlert

        self.result, self.on_alert, self.on_event = result, on_alert, on_event
        self.trusted = signing.load_trusted(signers) if signers is not None else {}
        rclpy.init(args=[])
        self.node = rclpy.create_node("scourwatch_run")
        sub = self.node.create_subscription
        sub(ScourAlert, contract.ALERTS.name, self._alert, qos_profile(contract.ALERTS.qos))
        sub(ModalEstimates, contract.MODES.name, self._modes, qos_profile(contract.MODES.qos))
        sub(Clock, contract.CLOCK_TOPIC.name, self._clock, qos_profile(contract.CLOCK_TOPIC.qos))
        diag = contract.message_type(contract.DIAGNOSTICS.type)
        sub(diag, contract.DIAGNOSTICS.name, self._diagnostics, qos_profile(contract.DIAGNOSTICS.qos))

    def _alert(self, msg: Any) -> None:
        a = Alert.from_msg(msg)
        verdict = signing.check(msg, self.trusted)
        if not verdict.trusted:  # never taken for scour: said, and kept apart
            self.result.untrusted.append((a, verdict.reason))
            if self.on_event:
                self.on_event(f"UNTRUSTED alert ignored ({verdict.reason}): it claimed {a.text()}")
            return
        if any(x.pass_id == a.pass_id for x in self.result.alerts):
            return
        self.result.alerts.append(a)
        if self.on_alert:
            self.on_alert(a)

    def _modes(self, msg: Any) -> None:
        self.result.windows[int(msg.pass_id)] = {"ok": bool(msg.window_ok), "reason": msg.reason}
        self.result.last_window_wall = time.monotonic()

    def _diagnostics(self, msg: Any) -> None:
        for st in msg.status:
            if st.name == "scour_locator":
                values = {kv.key: kv.value for kv in st.values}
                try:
                    counts = (int(values["passes_reported"]), int(values["alerts"]))
                except (KeyError, ValueError):
                    counts = (0, 0)
                self.result.locator_counts = max(self.result.locator_counts, counts)
                self.result.decisions_pending = int(values.get("decisions_pending", "0") or 0)
                if "stream_told_s" in values:
                    self.result.stream_status = {
                        k: v for k, v in values.items() if k.startswith(("windows_", "stream_", "baseline"))
                    }
                    try:
                        told = float(values["stream_told_s"])
                    except ValueError:
                        told = -1.0
                    if told > self.result.stream_told_s:
                        self.result.stream_told_s, self.result.stream_told_wall = told, time.monotonic()
            if st.name == "scour_record" and st.level[0] >= 2 and not self.result.recording_error:
                self.result.recording_error = st.message
                if self.on_event:
                    self.on_event(f"scour_record: {st.message}")

    def _clock(self, msg: Any) -> None:
        if self.result.first_block_wall is None:
            self.result.first_block_wall = time.monotonic()

    def spin(self, seconds: float) -> None:
        """Handle what has arrived; an interrupt (rclpy's SIGINT handler shuts the context down,
        even in the middle of a turn: RCLError "context is not valid") ends the run as one."""
        import rclpy
        from rclpy.executors import ExternalShutdownException

        try:
            rclpy.spin_once(self.node, timeout_sec=seconds)
        except Exception as exc:
            if rclpy.ok():
                raise
            raise ExternalShutdownException() from exc

    def wait_for_recorder(self, n: NodeProcess, t0: float, limit_s: float = 60.0) -> None:
        """The recorder listens before anyone talks: wait for its subscriptions."""
        if n.name != "scour_record":
            return
        while self.node.count_subscribers(contract.DIAGNOSTICS.name) < 1 and n.returncode is None:
            if time.monotonic() - t0 > limit_s:
                raise TimeoutError(f"the recorder did not come up within {limit_s:g} s")
            time.sleep(0.05)

    def close(self) -> None:
        import rclpy

        self.node.destroy_node()
        rclpy.try_shutdown()
