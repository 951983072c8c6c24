"""The process graph: one process per node through the entry points, watched until the scenario ends.

No `ros2 launch` exists on PyPI; this is the small launcher SPEC §5 asks for. Every child gets
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and the chosen ``ROS_DOMAIN_ID``; stop is SIGINT, then
SIGTERM, then SIGKILL. The launcher's own small node subscribes to the alerts and modal estimates
to print alerts as they come and to know when every pass has been processed.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from msgs_schema import contract
from msgs_schema.records import Alert
from scour_ros.runtime import localhost_defaults, qos_profile
from scour_sim_node.config import SimulationConfig
from scour_sim_node.reference import reference_power
from scourwatch.scenario import Scenario


@dataclass
class NodeProcess:
    name: str
    cmd: list[str]
    log_path: Path
    proc: subprocess.Popen[bytes] | None = None
    log: Any = None
    restarts: int = 0
    restart_args: list[str] = field(default_factory=list)
    """Appended to the command from the first restart on (the locator: reload its baseline)."""
    restart_at: float | None = None
    """Monotonic time a restart is due (None: none pending)."""

    @property
    def restartable(self) -> bool:
        """Sensors and the locator come back; the sim (it would replay the scenario from the start)
        and the recorder (its bag is closed) do not: their death fails the run."""
        return self.name.startswith("scour_sensor_") or self.name == "scour_locator"

    def start(self, env: dict[str, str]) -> None:
        if self.log is None:
            self.log = open(self.log_path, "ab" if self.restarts else "wb")
        env = {**env, "SCOURWATCH_RESTARTS": str(self.restarts)}
        self.proc = subprocess.Popen(
            self.cmd + (self.restart_args if self.restarts else []),
            env=env,
            stdout=self.log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )

    def cpu_seconds(self) -> float | None:
        """User + system CPU time of the process so far (Linux /proc), s."""
        if self.proc is None:
            return None
        try:
            fields = Path(f"/proc/{self.proc.pid}/stat").read_text().rsplit(")", 1)[1].split()
            return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        except (OSError, IndexError, ValueError):
            return None

    @property
    def returncode(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    def tail(self, n: int = 8) -> str:
        try:
            lines = self.log_path.read_text(errors="replace").strip().splitlines()
        except OSError:
            return ""
        return "\n".join(lines[-n:])


@dataclass
class RunResult:
    alerts: list[Alert] = field(default_factory=list)
    windows: dict[int, dict[str, Any]] = field(default_factory=dict)
    failed: list[str] = field(default_factory=list)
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


def _entry_point(name: str) -> list[str]:
    exe = Path(sys.executable).parent / name
    if exe.exists():
        return [str(exe)]
    found = shutil.which(name)
    if found:
        return [found]
    module = {
        "scour-sim": "scour_sim_node.node",
        "scour-sensor": "sensor_nodes.node",
        "scour-locator": "locator_node.node",
        "scour-record": "scourwatch.bag.recorder",
        "scour-replay": "scourwatch.bag.replay",
    }
    return [sys.executable, "-m", module[name]]


def node_commands(
    scenario_path: Path,
    scenario: Scenario,
    params_file: Path | None,
    stats_dir: Path | None,
    extra: dict[str, list[str]],
    bag: Path | None = None,
    replay: Path | None = None,
    rate: float = 1.0,
) -> list[tuple[str, list[str]]]:
    """(name, argv) of every node of the graph, parameters on the ROS command line."""
    common = ["--params-file", str(params_file)] if params_file else []

    def ros(node: str, params: dict[str, Any]) -> list[str]:
        args = ["--ros-args", "-r", f"__node:={node}", *common]
        for k, v in params.items():
            args += ["-p", f"{k}:={v}"]
        if stats_dir is not None:
            args += ["-p", f"stats_file:={stats_dir / (node + '.json')}"]
        return args + extra.get(node, [])

    out = []
    if bag is not None:
        out.append(
            ("scour_record", _entry_point("scour-record") + ros("scour_record", {"bag": bag.resolve()}))
        )
    if replay is not None:
        raw = [contract.raw(s).name for s in contract.SENSORS]
        argv = [str(replay.resolve()), "--rate", str(rate), "--topics", *raw, "--clock"]
        argv += ["--subscribers", "2" if bag is not None else "1"]
        out.append(("scour_replay", _entry_point("scour-replay") + argv + ros("scour_replay", {})))
    else:
        n = 2 if bag is not None else 1
        sim = {
            "scenario_file": scenario_path.resolve(),
            "subscribers_per_raw_topic": n,
            "subscribers_per_sensor_topic": n,
        }
        out.append(("scour_sim", _entry_point("scour-sim") + ros("scour_sim", sim)))
    power = reference_power(SimulationConfig(dt=scenario.dt))  # the 32 s window, whatever the scenario's
    for k, s in enumerate(contract.SENSORS):
        params = {
            "sensor_id": s,
            "snr": float(scenario.snr[s]),
            "seed": scenario.seed * 100 + k,
            "reference_power": repr(power[s]),
            "subscribers": 2 if bag is not None else 1,
        }
        if scenario.faults.get(s):
            params["faults"] = "'" + scenario.faults_json(s) + "'"  # a YAML string, not a list
        out.append((f"scour_sensor_{s}", _entry_point("scour-sensor") + ros(f"scour_sensor_{s}", params)))
    out.append(
        (
            "scour_locator",
            _entry_point("scour-locator")
            + ros("scour_locator", {"baseline_passes": scenario.baseline_passes}),
        )
    )
    return out


def run_graph(
    scenario_path: Path,
    params_file: Path | None = None,
    domain_id: int = 42,
    log_dir: Path = Path("out/logs"),
    stats_dir: Path | None = None,
    on_alert: Any = None,
    timeout_s: float | None = None,
    extra_args: dict[str, list[str]] | None = None,
    bag: Path | None = None,
    replay: Path | None = None,
    rate: float = 1.0,
    max_restarts: int = 3,
    backoff_s: float = 0.5,
    on_event: Any = None,
    wrappers: dict[str, list[str]] | None = None,
) -> RunResult:
    """Start the graph and watch it until every pass is processed. A sensor or the locator that
    dies is restarted up to ``max_restarts`` times, after ``backoff_s`` × 2^attempt (logged, and
    reported through ``on_event``); a node out of restarts, the sim or the recorder failing
    fails the run."""
    scenario = Scenario.from_yaml(scenario_path)
    env = localhost_defaults(domain_id=domain_id)
    os.environ.update(env)  # the launcher's own monitor node too
    log_dir.mkdir(parents=True, exist_ok=True)
    if stats_dir is not None:
        stats_dir.mkdir(parents=True, exist_ok=True)
    commands = node_commands(
        scenario_path, scenario, params_file, stats_dir, extra_args or {}, bag, replay, rate
    )
    unknown = set(wrappers or {}) - {name for name, _ in commands}
    if unknown:
        raise ValueError(f"--wrap: no node named {', '.join(sorted(unknown))}")
    keep = _locator_baseline_files(params_file, log_dir)
    nodes = [
        NodeProcess(
            name,
            (wrappers or {}).get(name, []) + cmd + (keep[0] if name == "scour_locator" else []),
            log_dir / f"{name}.log",
            restart_args=keep[1] if name == "scour_locator" else [],
        )
        for name, cmd in commands
    ]
    simulated = sum(
        100.0 / (p.speed_kmh / 3.6) + 60.0 / (p.speed_kmh / 3.6) + scenario.free_vibration_s
        for p in scenario.passes
    )
    timeout_s = timeout_s if timeout_s is not None else 120.0 + simulated / 2.0

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rosgraph_msgs.msg import Clock
    from scour_msgs.msg import ModalEstimates, ScourAlert

    result = RunResult()
    rclpy.init(args=[])
    monitor = rclpy.create_node("scourwatch_run")

    def alert_cb(msg: Any) -> None:
        a = Alert.from_msg(msg)
        if any(x.pass_id == a.pass_id for x in result.alerts):
            return
        result.alerts.append(a)
        if on_alert:
            on_alert(a)

    def modes_cb(msg: Any) -> None:
        result.windows[int(msg.pass_id)] = {"ok": bool(msg.window_ok), "reason": msg.reason}
        result.last_window_wall = time.monotonic()

    def diagnostics_cb(msg: Any) -> None:
        for st in msg.status:
            if st.name == "scour_record" and st.level[0] >= 2 and not result.recording_error:
                result.recording_error = st.message
                if on_event:
                    on_event(f"scour_record: {st.message}")

    def clock_cb(msg: Any) -> None:
        if result.first_block_wall is None:
            result.first_block_wall = time.monotonic()

    q = qos_profile
    monitor.create_subscription(ScourAlert, contract.ALERTS.name, alert_cb, q(contract.ALERTS.qos))
    monitor.create_subscription(ModalEstimates, contract.MODES.name, modes_cb, q(contract.MODES.qos))
    monitor.create_subscription(Clock, contract.CLOCK_TOPIC.name, clock_cb, q(contract.CLOCK_TOPIC.qos))
    monitor.create_subscription(
        contract.message_type(contract.DIAGNOSTICS.type),
        contract.DIAGNOSTICS.name,
        diagnostics_cb,
        q(contract.DIAGNOSTICS.qos),
    )
    t0 = time.monotonic()
    try:
        for n in nodes:
            n.start(env)
            if n.name == "scour_record":
                # The recorder listens before anyone talks: wait for its subscriptions.
                while monitor.count_subscribers(contract.DIAGNOSTICS.name) < 1 and n.returncode is None:
                    if time.monotonic() - t0 > 60:
                        raise TimeoutError("the recorder did not come up within 60 s")
                    time.sleep(0.05)
        while True:
            rclpy.spin_once(monitor, timeout_sec=0.1)
            now = time.monotonic()
            for n in nodes:
                rc = n.returncode
                if n.restart_at is not None and now >= n.restart_at:
                    n.restart_at = None
                    n.start(env)
                elif rc is not None and rc != 0 and n.restart_at is None and n.name not in result.failed:
                    if n.restartable and n.restarts < max_restarts:
                        delay = backoff_s * 2**n.restarts
                        n.restarts += 1
                        n.restart_at = now + delay
                        event = {
                            "node": n.name,
                            "exit": rc,
                            "attempt": n.restarts,
                            "backoff_s": delay,
                            "t_s": round(now - t0, 3),
                        }
                        result.restarts.append(event)
                        if on_event:
                            on_event(
                                f"{n.name} exited with status {rc}; restart {n.restarts}/{max_restarts} "
                                f"in {delay:g} s"
                            )
                    else:
                        result.failed.append(n.name)
            if result.failed:
                break
            last = len(scenario.passes) - 1
            locator_restarted = any(e["node"] == "scour_locator" for e in result.restarts)
            if locator_restarted and last in result.windows and len(result.windows) < len(scenario.passes):
                # Passes whose data reached only a locator that died: nobody will report them.
                result.lost_passes = sorted(set(range(len(scenario.passes))) - set(result.windows))
                if on_event:
                    on_event(f"passes lost to the locator's restart: {result.lost_passes}")
            if len(result.windows) >= len(scenario.passes) or result.lost_passes:
                t_end = time.monotonic() + 0.5  # the last alert may trail its modal estimates
                while time.monotonic() < t_end:
                    rclpy.spin_once(monitor, timeout_sec=0.05)
                break
            if time.monotonic() - t0 > timeout_s:
                result.timed_out = True
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        result.interrupted = True
    finally:
        result.wall_s = time.monotonic() - t0
        for n in nodes:
            cpu = n.cpu_seconds()
            if cpu is not None:
                result.cpu_s[n.name] = cpu
        # The recorder stops last, so it holds everything the others published.
        _stop([n for n in nodes if n.name != "scour_record"])
        _stop([n for n in nodes if n.name == "scour_record"])
        for n in nodes:
            if (
                n.returncode not in (0, None, -signal.SIGINT, 130)
                and n.name not in result.failed
                and not result.interrupted
            ):
                result.failed.append(n.name)
            if n.log:
                n.log.close()
        monitor.destroy_node()
        rclpy.try_shutdown()
    if stats_dir is not None:
        for f in sorted(stats_dir.glob("*.json")):
            try:
                result.stats[f.stem] = json.loads(f.read_text())
            except ValueError:
                result.stats[f.stem] = {"error": "unreadable"}
    return result


def _locator_baseline_files(params_file: Path | None, log_dir: Path) -> tuple[list[str], list[str]]:
    """(first-life args, restart args) so that a restarted locator reloads the baseline its first
    life learnt, rather than learning a new one from a bridge that may be scoured by then. The
    user's own ``baseline_file`` / ``save_baseline_file`` (params file) are respected."""
    from msgs_schema.params import read_params_file

    user: dict[str, Any] = {}
    if params_file is not None:
        doc = read_params_file(params_file) or {}
        for node in ("/**", "**", "scour_locator"):
            user.update(((doc.get(node) or {}).get("ros__parameters")) or {})
    if user.get("baseline_file"):
        return [], []  # every life loads it already
    save = user.get("save_baseline_file")
    first: list[str] = []
    if not save:
        save = str((log_dir / "scour_locator.baseline.json").resolve())
        Path(save).unlink(missing_ok=True)  # this run's own file: never a previous run's baseline
        first = ["-p", f"save_baseline_file:={save}"]
    return first, ["-p", f"baseline_file:={save}"]


def _stop(nodes: list[NodeProcess], grace_s: float = 8.0) -> None:
    """SIGINT, then SIGTERM, then SIGKILL. The grace covers a node's exit path: up to 5 s waiting
    for its last messages to be acknowledged (``ScourNode.on_shutdown``)."""
    alive = [n for n in nodes if n.proc is not None and n.proc.poll() is None]
    for n in alive:
        assert n.proc is not None
        try:
            n.proc.send_signal(signal.SIGINT)
        except ProcessLookupError:
            pass
    deadline = time.monotonic() + grace_s
    for sig in (signal.SIGTERM, signal.SIGKILL):
        for n in alive:
            assert n.proc is not None
            try:
                n.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        alive = [n for n in alive if n.proc is not None and n.proc.poll() is None]
        for n in alive:
            assert n.proc is not None
            try:
                os.killpg(n.proc.pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + 2.0
