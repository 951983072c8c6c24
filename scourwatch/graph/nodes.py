"""The graph's node processes: each node's command line from a scenario and the run's options, the
process that runs it, and the by-hand script that starts the same graph from a shell."""

from __future__ import annotations

import os
import shlex
import shutil
import signal
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from locator_node.compensate import SITE_COMPENSATION, SITE_FALSE_ALARM_RATE, SITE_PERSIST
from locator_node.stream import STREAM_FALSE_ALARM_RATE, STREAM_PERSIST
from msgs_schema import contract
from scour_ros.runtime import localhost_defaults, teardown_code
from scour_sim_node.config import SimulationConfig
from scourwatch.graph.scenario import Scenario
from scourwatch.security.placement import (
    MONITOR,
    Placement,
    node_params,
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
        """The exit status the node meant: one its own teardown watchdog ended after the node's work
        was done reads as the code it named (``scour_ros.runtime.teardown_code``)."""
        rc = None if self.proc is None else self.proc.poll()
        return teardown_code(rc, self.tail(3)) if rc == -signal.SIGKILL else rc

    def tail(self, n: int = 8) -> str:
        try:
            lines = self.log_path.read_text(errors="replace").strip().splitlines()
        except OSError:
            return ""
        return "\n".join(lines[-n:])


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
    # Every node that reads the sensors' topics learns the bridge's sensors from its file.
    bridge = {"bridge_file": scenario.bridge_file} if scenario.bridge_file else {}
    if foxglove is not None:
        host, port = foxglove
        out.append(
            (
                "scour_foxglove",
                _entry_point("scour-foxglove")
                + ros("scour_foxglove", {"host": host, "port": port, **bridge}),
            )
        )
    if bag is not None:
        out.append(
            (
                "scour_record",
                _entry_point("scour-record") + ros("scour_record", {"bag": bag.resolve(), **bridge}),
            )
        )
    if scenario.recording is not None and replay is None:
        replay = scenario.recording.bag
    if replay is not None:
        raw = [contract.raw(s).name for s in scenario.sensor_names]
        if scenario.axle_detector is not None:
            raw.append(contract.AXLE_CROSSINGS.name)
        if scenario.world.site is not None:  # the thermometers are the world's too
            raw += [contract.temperature(t).name for t in contract.THERMOMETERS]
        argv = [str(replay.resolve()), "--rate", str(rate), "--topics", *raw, "--clock"]
        argv += ["--subscribers", str(readers)]
        out.append(("scour_replay", _entry_point("scour-replay") + argv + ros("scour_replay", {})))
    elif scenario.imu is None:  # an imu scenario's producers are the drivers, started apart
        sim = {
            "scenario_file": scenario_path.resolve(),
            "subscribers_per_raw_topic": readers,
            "subscribers_per_sensor_topic": readers,
            "axle_strips": scenario.axle_detector is not None,
        }
        out.append(("scour_sim", _entry_point("scour-sim") + ros("scour_sim", sim)))
    for s, params in _sensor_params(scenario, readers).items():
        out.append((f"scour_sensor_{s}", _entry_point("scour-sensor") + ros(f"scour_sensor_{s}", params)))
    axle = scenario.axle_detector
    if axle is not None:
        a = {"jitter_s": axle.jitter_s, "latency_s": axle.latency_s, "miss_rate": axle.miss_rate}
        a["seed"] = scenario.seed * 100 + 9
        out.append(("scour_axle", _entry_point("scour-axle") + ros("scour_axle", a)))
    locator = _locator_params(scenario, params_file)
    out.append(("scour_locator", _entry_point("scour-locator") + ros("scour_locator", locator)))
    return out


def _sensor_params(scenario: Scenario, readers: int) -> dict[str, dict[str, Any]]:
    """Each sensor node's parameters: its accelerometer, seed, noise reference, faults."""
    if scenario.recording is not None or scenario.imu is not None:
        return _recorded_sensor_params(scenario, readers)
    power = None if scenario.noise_in_density else _reference_power(scenario.dt)
    out = {}
    for k, s in enumerate(scenario.sensor_names):
        spec = scenario.sensors[s]
        params: dict[str, Any] = {
            "sensor_id": s,
            **({"bridge_file": scenario.bridge_file} if scenario.bridge_file else {}),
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
        out[s] = params
    return out


def _recorded_sensor_params(scenario: Scenario, readers: int) -> dict[str, dict[str, Any]]:
    """Real sensors (a recording's, or drivers' Imu): their samples pass as they are, at their rate,
    and the sensors find their episodes."""
    bridge = {"bridge_file": scenario.bridge_file} if scenario.bridge_file else {}
    out: dict[str, dict[str, Any]] = {}
    for s in scenario.sensor_names:
        p: dict[str, Any] = {"sensor_id": s, **bridge, "subscribers": readers, "stream": True}
        if scenario.imu is not None:
            imu = scenario.imu
            p |= {"input": "imu", "input_topic": imu.topic_of(s), "axis": imu.axis, "imu_qos": imu.qos}
            p |= {"imu_rate_tolerance": float(imu.rate_tolerance), "sample_rate_hz": float(imu.rate_hz)}
        else:
            assert scenario.recording is not None
            p |= {"input": "recorded", "sample_rate_hz": float(scenario.recording.rate_hz)}
        out[s] = p
    return out


def _locator_params(scenario: Scenario, params_file: Path | None) -> dict[str, Any]:
    """The locator's parameters the scenario's kind asks for (a stream, the axle detector, a site),
    the params file's own choices kept."""
    locator: dict[str, Any] = {"baseline_passes": scenario.baseline_passes}
    if scenario.bridge_file:
        locator["bridge_file"] = scenario.bridge_file
    defaults: dict[str, Any] = {}  # what the scenario's kind asks of the locator, unless the params file says
    if scenario.stream:
        locator["stream"] = True
        # Thousands of windows a day: the stream's alarm rate and persistence (locator_node.stream).
        defaults |= {"false_alarm_rate": STREAM_FALSE_ALARM_RATE, "persist": STREAM_PERSIST}
    if scenario.axle_detector is not None:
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
    return locator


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


MANAGED = ["-p", "autostart:=false"]
"""A first life waits to be configured and activated by the launcher (scourwatch.graph.lifecycle)."""
SELF_STARTING = ["-p", "autostart:=true"]
"""A restarted life comes up by itself (the graph is already running)."""
SUPERVISED_SENSOR = ["-p", "give_up_unmatched:=true"]
"""A sensor of a launcher's run gives up when its readers never match: the launcher restarts it."""


def build_nodes(options: RunOptions, scenario: Scenario, managed: bool = True) -> list[NodeProcess]:
    """Every node process of the graph, with the locator's baseline-file policy applied; each
    ``managed`` (brought up by the launcher's transitions) unless told (a person's commands)."""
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
    life = (MANAGED, SELF_STARTING) if managed else ([], [])

    def supervised(name: str) -> list[str]:
        return SUPERVISED_SENSOR if managed and name.startswith("scour_sensor_") else []

    return [
        NodeProcess(
            name,
            options.wrappers.get(name, [])
            + cmd
            + (keep[0] if name == "scour_locator" else [])
            + life[0]
            + supervised(name),
            options.log_dir / f"{name}.log",
            restart_args=(keep[1] if name == "scour_locator" else []) + life[1],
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


BY_HAND_LINGER_S = 15.0
"""The by-hand script's wait after the simulator's last pass: the locator's last decision (a
first FE inversion takes seconds) and its alert."""


def by_hand_script(options: RunOptions) -> str:
    """A shell script that starts the graph's nodes one by one, as ``scourwatch run`` would."""
    lines = [
        "# The graph by hand, as `scourwatch run` starts it (same parameters, same seeds, same result):",
        "# `bash` this file, or paste each command into its own shell (without the &). Consumers first;",
        "# the simulator waits for them and exits after the last pass; this script then gives the",
        f"# locator {BY_HAND_LINGER_S:g} s for its last decision and stops every node (Ctrl-C does too).",
        *shell_exports(options.domain_id),
    ]
    for name, argv in by_hand_commands(options):
        lines += [f"# {name}", shlex.join(argv) + " &"]
    ending = ["wait $!", f"sleep {BY_HAND_LINGER_S:g}", "kill -INT $(jobs -p) 2>/dev/null", "wait"]
    return "\n".join([*lines, "trap 'kill -INT $(jobs -p) 2>/dev/null' INT TERM", *ending])


def by_hand_commands(options: RunOptions) -> list[tuple[str, list[str]]]:
    """What ``build_nodes`` would start, as commands a person types (programs by name, from the
    venv's PATH), consumers first: every producer waits for its readers anyway."""
    from scourwatch.graph.scenario import Scenario

    processes = build_nodes(options, Scenario.from_yaml(options.scenario_path), managed=False)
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
