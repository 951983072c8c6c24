"""The process graph: one process per node through the entry points, watched until the scenario ends.

No `ros2 launch` exists on PyPI; this is the small launcher SPEC §5 asks for. Every child gets
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and the chosen ``ROS_DOMAIN_ID``; stop is SIGINT, then
SIGTERM, then SIGKILL. The launcher's own small node subscribes to the alerts and modal estimates
to print alerts as they come and to know when every pass has been processed."""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from scour_ros.runtime import localhost_defaults
from scourwatch.graph.lifecycle import LINK_WAIT_S, LifecycleDriver, order
from scourwatch.graph.monitor import Monitor, RunResult
from scourwatch.graph.nodes import RunOptions, build_nodes
from scourwatch.graph.scenario import Scenario
from scourwatch.graph.supervisor import Supervisor
from scourwatch.security.placement import (
    MONITOR,
    monitor_signers,
    participant_env,
    renew_profile,
)

TIMEOUT_BASE_S = 120.0
"""Start-up allowance of a run: imports, discovery, the numba cache, the first FE inversion."""


APPROACH_M, EXIT_M = 100.0, 60.0
"""Road a pass covers besides its free vibration: the approach and the deck plus the truck's exit."""


PACE_FLOOR = 2.0
"""The timeout assumes the graph keeps at least this × real time."""


def default_timeout_s(scenario: Scenario) -> float:
    """Wall time a run may take before it is called stuck."""
    if scenario.world.traffic is not None:
        return TIMEOUT_BASE_S + scenario.world.traffic.duration_s / PACE_FLOOR
    if scenario.recording is not None:
        return TIMEOUT_BASE_S + scenario.recording.duration_s / PACE_FLOOR
    if scenario.imu is not None:
        return float("inf")  # live drivers: until stopped, or quiet (imu.end_after_quiet_s)
    simulated = sum(
        (APPROACH_M + EXIT_M) / (p.speed_kmh / 3.6) + scenario.free_vibration_s for p in scenario.passes
    )
    return TIMEOUT_BASE_S + simulated / PACE_FLOOR


def run_graph(options: RunOptions, on_alert: Any = None, on_event: Any = None) -> RunResult:
    """Start the graph and watch it until every pass is processed (or it fails, times out or is
    interrupted). ``on_alert(Alert)`` hears each alert as it comes, ``on_event(str)`` restarts and
    recording trouble."""
    from rclpy.executors import ExternalShutdownException

    scenario = Scenario.from_yaml(options.scenario_path)
    env = localhost_defaults(domain_id=options.domain_id)
    os.environ.update(env)  # the launcher's own monitor node too
    options.log_dir.mkdir(parents=True, exist_ok=True)
    if options.stats_dir is not None:
        options.stats_dir.mkdir(parents=True, exist_ok=True)
    nodes = build_nodes(options, scenario)
    if options.secure is not None:  # the monitor too is a participant of the TLS network
        os.environ.update(participant_env(options.log_dir / "tls" / f"{MONITOR}.xml"))
    timeout_s = options.timeout_s if options.timeout_s is not None else default_timeout_s(scenario)
    result = RunResult()
    monitor = Monitor(result, on_alert, on_event, monitor_signers(options.secure))
    tls = options.log_dir / "tls"
    secure = options.secure
    supervisor = Supervisor(
        nodes, env, options.max_restarts, options.backoff_s,
        None if secure is None else (lambda n: renew_profile(secure, tls, n.name)),
    )  # fmt: skip
    driver = LifecycleDriver(monitor.node, monitor.spin)

    def ready(n: Any) -> None:  # the recorder listens before anyone talks
        if n.name == "scour_record":  # alone, renewed like the rest when the launcher cannot see it
            _bring_up_all(driver, supervisor, [n], on_event)
        monitor.wait_for_recorder(n, supervisor.t0)

    try:
        supervisor.start(ready)
        _bring_up_all(driver, supervisor, [n for n in nodes if n.name != "scour_record"], on_event)
        _watch(scenario, supervisor, monitor, result, timeout_s, on_event)
        if options.foxglove is not None and not result.timed_out and not supervisor.failed:
            _let_live_views_show(monitor)
    except (KeyboardInterrupt, ExternalShutdownException):
        result.interrupted = True
    finally:
        result.wall_s = time.monotonic() - supervisor.t0
        result.cpu_s = {n.name: cpu for n in nodes if (cpu := n.cpu_seconds()) is not None}
        supervisor.stop(result.interrupted)
        result.failed, result.restarts = supervisor.failed, supervisor.restarts
        result.failed_why = supervisor.why
        monitor.close()
    if options.stats_dir is not None:
        result.stats = _read_stats(options.stats_dir)
    return result


def _bring_up_all(driver: LifecycleDriver, supervisor: Supervisor, nodes: list[Any], on_event: Any) -> None:
    """Configure them all at once, then activate them in order, consumers first."""
    by_name = {n.name: n for n in nodes}

    def renew(name: str) -> None:  # under --secure on a port of its own: see renew_profile
        if on_event:
            on_event(f"{name}: not seen by the launcher {LINK_WAIT_S:g} s after its start; started again")
        supervisor.renew(by_name[name])

    failed = driver.configure_all({n.name: _alive(n) for n in nodes}, renew)
    for name, why in failed.items():
        _refused(supervisor, by_name[name], why, on_event)
    if supervisor.failed:
        return
    for name in order(n for n in by_name if n not in failed):
        refused = driver.change(name, "activate", _alive(by_name[name]))
        if refused is not None:
            _refused(supervisor, by_name[name], refused, on_event)
            if supervisor.failed:
                return


def _alive(n: Any) -> Callable[[], bool]:
    return lambda: n.returncode is None


def _refused(supervisor: Supervisor, n: Any, why: str, on_event: Any) -> None:
    """A node that did not come up: one that refuses (alive) fails the run; one that died is the
    supervisor's: restarted (its new life starts itself) or failed, as any node that dies."""
    deadline = time.monotonic() + 3.0  # a refused configure ends its process with its own line
    while n.returncode is None and time.monotonic() < deadline:
        time.sleep(0.05)
    if n.returncode is not None:
        return
    supervisor.failed.append(n.name)
    supervisor.why[n.name] = why
    if on_event:
        on_event(why)


def _watch(
    scenario: Scenario,
    supervisor: Supervisor,
    monitor: Monitor,
    result: RunResult,
    timeout_s: float,
    on_event: Any,
) -> None:
    """Until every pass is reported (a stream: told to its end), a node fails, the passes left
    can no longer come, or time's up."""
    n_passes = len(scenario.passes)
    stream = scenario.stream
    while True:
        monitor.spin(0.1)
        for text in supervisor.poll():
            if on_event:
                on_event(text)
        if supervisor.failed:
            return
        if supervisor.locator_restarted and n_passes - 1 in result.windows and len(result.windows) < n_passes:
            # Passes whose data reached only a locator that died: nobody will report them.
            result.lost_passes = sorted(set(range(n_passes)) - set(result.windows))
            if on_event:
                on_event(f"passes lost to the locator's restart: {result.lost_passes}")
        if stream:
            producer_done = any(
                n.name in ("scour_sim", "scour_replay") and n.returncode == 0 for n in supervisor.nodes
            ) or _drivers_quiet(scenario, result)
            if _stream_done(result, producer_done):
                wait_for_alerts(monitor, result)
                return
        elif len(result.windows) >= n_passes or result.lost_passes:
            wait_for_alerts(monitor, result)
            return
        if time.monotonic() - supervisor.t0 > timeout_s:
            result.timed_out = True
            return


def _drivers_quiet(scenario: Scenario, result: RunResult) -> bool:
    """An imu scenario that ends when its drivers stop: the locator has been told something and
    nothing new for ``imu.end_after_quiet_s``."""
    imu = scenario.imu
    if imu is None or imu.end_after_quiet_s <= 0 or result.stream_told_s < 0:
        return False
    return time.monotonic() - result.stream_told_wall >= imu.end_after_quiet_s


STREAM_QUIET_S = 3.0
"""A stream is over once its producer has exited and the locator's told point has not moved for
this long (its status comes every second): every block in flight has been taken by then."""


def _stream_done(result: RunResult, producer_done: bool) -> bool:
    """The producer has published the whole stream and the graph has drained: the locator has
    no decision pending and has been told all it will be."""
    if not producer_done or result.stream_told_s < 0 or result.decisions_pending:
        return False
    return time.monotonic() - result.stream_told_wall >= STREAM_QUIET_S


ALERT_WAIT_S = 10.0
"""How long the last alerts may trail the last modal estimates: a sample lost on the wire is
only repaired after its writer's next heartbeat (Fast DDS: 3 s), and under load the foxglove
bridge's traffic made that happen to the alert (the run ended 0.5 s after the modes, alert-less)."""


LIVE_VIEW_FLUSH_S = 2.0
"""With a live view (``--foxglove``), the graph stays up this long after the last alert: the
bridge gets the alerts by DDS as the monitor does, and must still send them to its clients (a run
that stopped as soon as the monitor had the alert closed the WebSocket before the client got it)."""


def _let_live_views_show(monitor: Monitor) -> None:
    t_end = time.monotonic() + LIVE_VIEW_FLUSH_S
    while time.monotonic() < t_end:
        monitor.spin(0.05)


def wait_for_alerts(monitor: Monitor, result: RunResult) -> None:
    """Until the locator's status says it has reported every pass heard, has no decision still
    being taken (a pass is reported on /scour/modes before its alert is published: a status
    between the two counts the pass without its alert), and the monitor holds as many alerts as
    it published; or ``ALERT_WAIT_S`` (a restarted locator counts from zero). Alerts the locator
    says it published and the run never heard are kept in ``alerts_unheard``: said, never lost
    quietly."""
    t_end = time.monotonic() + ALERT_WAIT_S
    while time.monotonic() < t_end:
        monitor.spin(0.05)
        passes, alerts = result.locator_counts
        if passes >= len(result.windows) and len(result.alerts) >= alerts and not result.decisions_pending:
            return
    result.alerts_unheard = max(0, result.locator_counts[1] - len(result.alerts))


def _read_stats(stats_dir: Path) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in sorted(stats_dir.glob("*.json")):
        try:
            out[f.stem] = json.loads(f.read_text())
        except ValueError:
            out[f.stem] = {"error": "unreadable"}
    return out
