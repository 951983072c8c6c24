"""The process graph: one process per node through the entry points, watched until the scenario ends.

No `ros2 launch` exists on PyPI; this is the small launcher SPEC §5 asks for. Every child gets
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and the chosen ``ROS_DOMAIN_ID``; stop is SIGINT, then
SIGTERM, then SIGKILL. The launcher's own small node subscribes to the alerts and modal estimates
to print alerts as they come and to know when every pass has been processed.
"""

from __future__ import annotations

import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from locator_node.compensate import SITE_COMPENSATION, SITE_FALSE_ALARM_RATE, SITE_PERSIST
from locator_node.stream import STREAM_FALSE_ALARM_RATE, STREAM_PERSIST
from msgs_schema import contract, signing
from msgs_schema.records import Alert
from scour_ros.runtime import localhost_defaults, qos_profile
from scour_sim_node.config import SimulationConfig
from scourwatch.graph.scenario import Scenario
from scourwatch.security.placement import (
    MONITOR,
    Placement,
    monitor_signers,
    node_params,
    participant_env,
    transport_plan,
    write_profiles,
)
from sensor_nodes.noise import REFERENCE_POWER_M2S4
from sensor_nodes.physics import SENSOR_KEYS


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
    env: dict[str, str] = field(default_factory=dict)
    """This node's own environment over the run's (``--secure``: its TLS profile)."""
    stopped: str = ""
    """How the launcher stopped it: the signals sent and when it went (empty: it ended alone)."""

    @property
    def restartable(self) -> bool:
        """Sensors and the locator come back; the sim (it would replay the scenario from the start)
        and the recorder (its bag is closed) do not: their death fails the run."""
        return self.name.startswith("scour_sensor_") or self.name in ("scour_locator", "scour_axle")

    def start(self, env: dict[str, str]) -> None:
        if self.log is None:
            self.log = open(self.log_path, "ab" if self.restarts else "wb")
        env = {**env, **self.env, "SCOURWATCH_RESTARTS": str(self.restarts)}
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
    untrusted: list[tuple[Alert, str]] = field(default_factory=list)
    """Alerts heard that were not signed by a trusted signer (and why): never counted as alerts."""


_PROGRAMS = (
    "scour-sim",
    "scour-sensor",
    "scour-axle",
    "scour-locator",
    "scour-record",
    "scour-replay",
    "scour-foxglove",
)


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
        "scour-foxglove": "scourwatch.live.foxglove_bridge",
    }
    if name == "scour-axle":  # a second entry point of sensor_nodes.node
        return [
            sys.executable,
            "-c",
            "import sys; from sensor_nodes.node import axle_main; sys.exit(axle_main())",
        ]
    return [sys.executable, "-m", module[name]]


def _yaml_float(v: float) -> str:
    """A float as YAML 1.1 reads it back as one (``1e-06`` is a string there; ``1.0e-06`` is not)."""
    text = repr(v)
    mantissa, e, exponent = text.partition("e")
    return f"{mantissa}.0e{exponent}" if e and "." not in mantissa else text


def node_commands(
    scenario_path: Path,
    scenario: Scenario,
    params_file: Path | None,
    stats_dir: Path | None,
    extra: dict[str, list[str]],
    bag: Path | None = None,
    replay: Path | None = None,
    rate: float = 1.0,
    foxglove: tuple[str, int] | None = None,
    placement: Placement | None = None,
) -> list[tuple[str, list[str]]]:
    """(name, argv) of every node of the graph, parameters on the ROS command line; each node's
    keys from ``placement`` (``--secure``; None: the local signer signs the alerts)."""
    common = ["--params-file", str(params_file)] if params_file else []

    def ros(node: str, params: dict[str, Any]) -> list[str]:
        params = {**params, **node_params(node, placement)}
        args = ["--ros-args", "-r", f"__node:={node}", *common]
        for k, v in params.items():
            args += ["-p", f"{k}:={_yaml_float(v) if isinstance(v, float) else v}"]
        if stats_dir is not None:
            args += ["-p", f"stats_file:={stats_dir / (node + '.json')}"]
        return args + extra.get(node, [])

    out = []
    # Every producer holds its output until all its readers are up: the graph's consumer (sensors
    # for raw topics, the locator for theirs), plus the recorder if asked. Not the Foxglove bridge
    # (ScourNode.graph_readers leaves it out): a live view that joins late misses the start and
    # re-serves the latched topics, while a sensor holding its output for it made the locator take
    # the sensor for lost.
    readers = 1 + (bag is not None)
    if foxglove is not None:
        host, port = foxglove
        out.append(
            (
                "scour_foxglove",
                _entry_point("scour-foxglove") + ros("scour_foxglove", {"host": host, "port": port}),
            )
        )
    if bag is not None:
        out.append(
            ("scour_record", _entry_point("scour-record") + ros("scour_record", {"bag": bag.resolve()}))
        )
    if replay is not None:
        raw = [contract.raw(s).name for s in contract.SENSORS]
        if scenario.axle_detector is not None:
            raw.append(contract.AXLE_CROSSINGS.name)
        if scenario.world.site is not None:  # the thermometers are the world's too
            raw += [contract.temperature(t).name for t in contract.THERMOMETERS]
        argv = [str(replay.resolve()), "--rate", str(rate), "--topics", *raw, "--clock"]
        argv += ["--subscribers", str(readers)]
        out.append(("scour_replay", _entry_point("scour-replay") + argv + ros("scour_replay", {})))
    else:
        sim = {
            "scenario_file": scenario_path.resolve(),
            "subscribers_per_raw_topic": readers,
            "subscribers_per_sensor_topic": readers,
            "axle_strips": scenario.axle_detector is not None,
        }
        out.append(("scour_sim", _entry_point("scour-sim") + ros("scour_sim", sim)))
    power = None if scenario.noise_in_density else _reference_power(scenario.dt)
    for k, s in enumerate(contract.SENSORS):
        spec = scenario.sensors[s]
        params: dict[str, Any] = {
            "sensor_id": s,
            "seed": scenario.seed * 100 + k,
            "subscribers": readers,
            **{key: float(getattr(spec, key)) for key in SENSOR_KEYS if key != "adc_bits"},
            "adc_bits": int(spec.adc_bits),
        }
        if power is not None:  # the SNR's reference (no simulator runs for a noise density)
            params |= {"snr": float(scenario.snr[s]), "reference_power": repr(power[s])}
        if scenario.faults.get(s):
            params["faults"] = "'" + scenario.faults_json(s) + "'"  # a YAML string, not a list
        if scenario.stream:
            params["stream"] = True
        out.append((f"scour_sensor_{s}", _entry_point("scour-sensor") + ros(f"scour_sensor_{s}", params)))
    axle = scenario.axle_detector
    if axle is not None:
        a = {"jitter_s": axle.jitter_s, "latency_s": axle.latency_s, "miss_rate": axle.miss_rate}
        a["seed"] = scenario.seed * 100 + 9
        out.append(("scour_axle", _entry_point("scour-axle") + ros("scour_axle", a)))
    locator: dict[str, Any] = {"baseline_passes": scenario.baseline_passes}
    defaults: dict[str, Any] = {}  # what the scenario's kind asks of the locator, unless the params file says
    if scenario.stream:
        locator["stream"] = True
        # Thousands of windows a day: the stream's alarm rate and persistence (locator_node.stream).
        defaults |= {"false_alarm_rate": STREAM_FALSE_ALARM_RATE, "persist": STREAM_PERSIST}
    if axle is not None:
        locator["departure_source"] = "axle"
    if scenario.world.site is not None:
        # The bridge meets weather: learn each frequency against the thermometers, alarm at the
        # rate the campaigns chose (docs/campaign/report.md).
        defaults |= {
            "compensation": SITE_COMPENSATION,
            "false_alarm_rate": SITE_FALSE_ALARM_RATE,
            "persist": SITE_PERSIST,
        }
    if defaults:
        user = _user_params(params_file, "scour_locator")
        locator |= {k: v for k, v in defaults.items() if k not in user}
    out.append(("scour_locator", _entry_point("scour-locator") + ros("scour_locator", locator)))
    return out


@dataclass(frozen=True)
class RunOptions:
    """How ``run_graph`` starts and watches the graph (``scourwatch run``'s flags)."""

    scenario_path: Path
    params_file: Path | None = None
    domain_id: int = 42
    log_dir: Path = Path("out/logs")
    stats_dir: Path | None = None
    """Each node writes its per-topic message counts here at exit (None: not asked)."""
    timeout_s: float | None = None
    """None: ``default_timeout_s`` of the scenario."""
    extra_args: dict[str, list[str]] = field(default_factory=dict)
    """More ROS arguments per node name."""
    bag: Path | None = None
    replay: Path | None = None
    rate: float = 1.0
    """Replay pace (× the recording's)."""
    max_restarts: int = 3
    backoff_s: float = 0.5
    """A restart waits backoff_s × 2^attempt."""
    wrappers: dict[str, list[str]] = field(default_factory=dict)
    """A command prefix per node name (``--wrap``: start it on another host or namespace)."""
    foxglove: tuple[str, int] | None = None
    """Serve the topics to Foxglove on (host, port) (``--foxglove``; None: no live view)."""
    secure: Placement | None = None
    """``--secure``: the network's keys and which host each node runs as (None: local signer)."""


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
    simulated = sum(
        (APPROACH_M + EXIT_M) / (p.speed_kmh / 3.6) + scenario.free_vibration_s for p in scenario.passes
    )
    return TIMEOUT_BASE_S + simulated / PACE_FLOOR


class Supervisor:
    """Starts the node processes and restarts those that may come back (the respawn policy of
    ros2/launch's process action): a sensor or the locator that dies returns after
    ``backoff_s`` × 2^attempt, at most ``max_restarts`` times; anything else failing fails the run."""

    def __init__(self, nodes: list[NodeProcess], env: dict[str, str], max_restarts: int, backoff_s: float):
        self.nodes, self.env = nodes, env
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
                n.start(self.env)
            elif rc is not None and rc != 0 and n.restart_at is None and n.name not in self.failed:
                if n.restartable and n.restarts < self.max_restarts:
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
        _stop([n for n in self.nodes if n.name != "scour_record"])
        _stop([n for n in self.nodes if n.name == "scour_record"])
        for n in self.nodes:
            if (
                n.returncode not in (0, None, -signal.SIGINT, 130)
                and n.name not in self.failed
                and not interrupted
            ):
                self._fail(n)
            if n.log:
                n.log.close()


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
                        k: v for k, v in values.items() if k.startswith(("windows_", "stream_"))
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
        import rclpy

        rclpy.spin_once(self.node, timeout_sec=seconds)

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


def build_nodes(options: RunOptions, scenario: Scenario) -> list[NodeProcess]:
    """Every node process of the graph, with the locator's baseline-file policy applied."""
    commands = node_commands(
        options.scenario_path, scenario, options.params_file, options.stats_dir, options.extra_args,
        options.bag, options.replay, options.rate, options.foxglove, options.secure,
    )  # fmt: skip
    unknown = set(options.wrappers) - {name for name, _ in commands}
    if unknown:
        raise ValueError(f"--wrap: no node named {', '.join(sorted(unknown))}")
    envs: dict[str, dict[str, str]] = {}
    if options.secure is not None:
        options.secure.check([MONITOR] + [name for name, _ in commands])
        plan = transport_plan(options.secure, [name for name, _ in commands], options.domain_id)
        envs = write_profiles(options.secure, plan, options.log_dir / "tls")
    keep = _locator_baseline_files(options.params_file, options.log_dir)
    return [
        NodeProcess(
            name,
            options.wrappers.get(name, []) + cmd + (keep[0] if name == "scour_locator" else []),
            options.log_dir / f"{name}.log",
            restart_args=keep[1] if name == "scour_locator" else [],
            env=envs.get(name, {}),
        )
        for name, cmd in commands
    ]


def shell_exports(domain_id: int) -> list[str]:
    """``export K=V`` lines that put a shell's processes where the graph's nodes are (loopback
    DDS profile, the domain, one BLAS thread)."""
    return export_lines(dict(sorted(localhost_defaults({}, domain_id).items())))


def export_lines(env: dict[str, str]) -> list[str]:
    """``export K=V`` lines, values shell-quoted, in ``env``'s order."""
    return [f"export {k}={shlex.quote(v)}" for k, v in env.items()]


def by_hand_script(options: RunOptions) -> str:
    """A shell script that starts the graph's nodes one by one, as ``scourwatch run`` would."""
    lines = [
        "# The graph by hand, as `scourwatch run` starts it (same parameters, same seeds, same result):",
        "# `bash` this file, or paste each command into its own shell (without the &). Consumers first;",
        "# the simulator waits for them and exits after the last pass; Ctrl-C stops the rest.",
        *shell_exports(options.domain_id),
    ]
    for name, argv in by_hand_commands(options):
        lines += [f"# {name}", shlex.join(argv) + " &"]
    return "\n".join([*lines, "wait"])


def by_hand_commands(options: RunOptions) -> list[tuple[str, list[str]]]:
    """What ``build_nodes`` would start, as commands a person types (programs by name, from the
    venv's PATH), consumers first: every producer waits for its readers anyway."""
    from scourwatch.graph.scenario import Scenario

    processes = build_nodes(options, Scenario.from_yaml(options.scenario_path))
    names = {str(Path(sys.executable).parent / p): p for p in _PROGRAMS}
    out = []
    for proc in processes:
        argv = [names.get(a, a) for a in proc.cmd]
        out.append((proc.name, argv))
    producers = ("scour_sim", "scour_replay")
    return [c for c in out if c[0] not in producers] + [c for c in out if c[0] in producers]


def _reference_power(dt: float) -> dict[str, float]:
    """Each sensor's SNR reference (m²/s⁴): the committed one of the default bridge at 1 kHz, else
    the reference pass simulated at ``dt`` (a second or two before the nodes can start)."""
    if dt == SimulationConfig().dt:
        return dict(REFERENCE_POWER_M2S4)
    from scour_sim_node.reference import reference_power  # numba and a pass: only when needed

    return reference_power(SimulationConfig(dt=dt))  # its 32 s window, whatever the scenario's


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
    supervisor = Supervisor(nodes, env, options.max_restarts, options.backoff_s)
    try:
        supervisor.start(lambda n: monitor.wait_for_recorder(n, supervisor.t0))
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
    traffic = scenario.world.traffic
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
        if traffic is not None:
            producer_done = any(
                n.name in ("scour_sim", "scour_replay") and n.returncode == 0 for n in supervisor.nodes
            )
            if _stream_done(result, producer_done):
                wait_for_alerts(monitor, result)
                return
        elif len(result.windows) >= n_passes or result.lost_passes:
            wait_for_alerts(monitor, result)
            return
        if time.monotonic() - supervisor.t0 > timeout_s:
            result.timed_out = True
            return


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
    """Until the locator's status says it has reported every pass heard and the monitor holds as
    many alerts as it published, or ``ALERT_WAIT_S`` (a restarted locator counts from zero)."""
    t_end = time.monotonic() + ALERT_WAIT_S
    while time.monotonic() < t_end:
        monitor.spin(0.05)
        passes, alerts = result.locator_counts
        if passes >= len(result.windows) and len(result.alerts) >= alerts:
            return


def _read_stats(stats_dir: Path) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in sorted(stats_dir.glob("*.json")):
        try:
            out[f.stem] = json.loads(f.read_text())
        except ValueError:
            out[f.stem] = {"error": "unreadable"}
    return out


def _user_params(params_file: Path | None, node: str) -> dict[str, Any]:
    """What a params file sets for ``node`` (its wildcard sections too)."""
    from msgs_schema.params import read_params_file

    user: dict[str, Any] = {}
    if params_file is not None:
        doc = read_params_file(params_file) or {}
        for section in ("/**", "**", node):
            user.update(((doc.get(section) or {}).get("ros__parameters")) or {})
    return user


def _locator_baseline_files(params_file: Path | None, log_dir: Path) -> tuple[list[str], list[str]]:
    """(first-life args, restart args) so that a restarted locator reloads the baseline its first
    life learnt, rather than learning a new one from a bridge that may be scoured by then. The
    user's own ``baseline_file`` / ``save_baseline_file`` (params file) are respected."""
    user = _user_params(params_file, "scour_locator")
    if user.get("baseline_file"):
        return [], []  # every life loads it already
    save = user.get("save_baseline_file")
    first: list[str] = []
    if not save:
        save = str((log_dir / "scour_locator.baseline.json").resolve())
        Path(save).unlink(missing_ok=True)  # this run's own file: never a previous run's baseline
        first = ["-p", f"save_baseline_file:={save}"]
    return first, ["-p", f"baseline_file:={save}"]


def _stop(nodes: list[NodeProcess], grace_s: float = 12.0) -> None:
    """SIGINT, then SIGTERM, then SIGKILL. The grace covers a node's exit path: up to 5 s waiting
    for its last messages to be acknowledged (``ScourNode.on_shutdown``; all 5 s when a reader has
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
