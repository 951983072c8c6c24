"""Every node's ROS parameters — name, type, default, allowed range, meaning — in one table.

Nodes declare their parameters from it (``declare``), and ``scourwatch run`` validates a params
file against it before anything starts (``validate_params_file``): an unknown node or key, a wrong
type or an out-of-range value is one clear message naming the field, never a node that dies later.
Pure Python: no rclpy import at module level.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from bridge_model.errors import UserError


class ParamError(UserError, ValueError):
    """A parameter (file) that cannot be used; the message names the field."""


@dataclass(frozen=True)
class Param:
    default: Any
    doc: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    required: bool = False
    """The node cannot start without it (its default is only a placeholder)."""

    def check(self, field: str, value: Any) -> Any:
        """``value`` converted to the default's type, or ParamError naming ``field``."""
        kind = type(self.default)
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if isinstance(value, bool) != (kind is bool) or not isinstance(value, kind):
            what = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
            raise ParamError(f"{field} = {value!r}: must be {what.get(kind, kind.__name__)}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ParamError(f"{field} = {value}: must be finite")
        if self.low is not None and value < self.low:
            raise ParamError(f"{field} = {value}: must be ≥ {self.low:g}")
        if self.high is not None and value > self.high:
            raise ParamError(f"{field} = {value}: must be ≤ {self.high:g}")
        if self.choices and value not in self.choices:
            raise ParamError(f"{field} = {value!r}: choose one of {', '.join(self.choices)}")
        return value


BRIDGE_FILE_DOC = "the scenario's bridge file (its sensors and supports); '': the paper's bridge"

COMMON = {
    "stats_file": Param("", "write per-topic message counts here at exit"),
    "autostart": Param(
        True,
        "configure and activate at start (false: wait for the lifecycle transitions, as `scourwatch run`"
        " drives them)",
    ),
    "use_sim_time": Param(False, "ROS time from /clock"),
}

NODES: dict[str, dict[str, Param]] = {
    "scour_sim": {
        "scenario_file": Param("", "scenario YAML (see scenarios/default.yaml)", required=True),
        "bridge_config": Param("", "bridge model YAML (keys of bridge_model.config); empty: the paper's"),
        "block_size": Param(250, "samples per published block", 1, 100_000),
        "realtime_factor": Param(40.0, "publish at most this × real time (0 = no limit)", 0.0),
        "wait_for_subscribers_s": Param(60.0, "give up if the graph is not up by then, s", 0.0),
        "subscribers_per_raw_topic": Param(1, "sensor nodes + recorders to wait for on raw topics", 0),
        "subscribers_per_sensor_topic": Param(1, "locators + recorders to wait for on sensor topics", 0),
        "axle_strips": Param(False, "publish the axles over the deck-end strips (for an axle detector)"),
        "max_lag_blocks": Param(
            1000,
            "hold the next block while a consumer is this many behind (< the blocks' QoS depth)",
            1,
            4000,
        ),
    },
    "scour_sensor": {
        "sensor_id": Param("S1", "this sensor's name in the bridge (the paper's: S1..S4)"),
        "bridge_file": Param("", BRIDGE_FILE_DOC),
        "input": Param(
            "sim",
            "what this sensor reads: sim (the simulator's noiseless world on the raw topic: this node"
            " adds the accelerometer's noise, range and ADC), recorded (a real recording on the raw"
            " topic, `scourwatch import`: its samples pass as they are) or imu (a driver's"
            " sensor_msgs/Imu on input_topic, placed by their stamps at sample_rate_hz)",
            choices=("sim", "recorded", "imu"),
        ),
        "input_topic": Param("", "input:=imu: the driver's Imu topic ('': /imu/<sensor_id>/data)"),
        "axis": Param(
            "x", "input:=imu: the Imu axis along the bridge (longitudinal)", choices=("x", "y", "z")
        ),
        "imu_rate_tolerance": Param(
            0.01, "input:=imu: a driver rate this fraction off sample_rate_hz is named", 1e-4, 0.5
        ),
        "imu_qos": Param(
            "sensor_data",
            "input:=imu: the subscription's QoS: sensor_data (best effort: matches every driver) or"
            " reliable (a reliable driver, nothing lost on the wire)",
            choices=("sensor_data", "reliable"),
        ),
        "snr": Param(10.0, "power SNR against the reference pass (sensor_nodes.noise)", 1e-6, 1e12),
        "seed": Param(
            -1,
            "seed of this sensor's noise (-1: the sensor's index 0–3; `scourwatch run` gives"
            " 100 × the scenario's seed + the index)",
            -1,
        ),
        "reference_power": Param(
            0.0, "signal power the SNR is against, m²/s⁴ (0: the default bridge's at 1 kHz)", 0.0
        ),
        "noise_density_ug": Param(
            0.0, "white noise density, µg/√Hz (0: the noise is set by snr; sensor_nodes.physics)", 0.0, 1e5
        ),
        "flicker_corner_hz": Param(0.0, "1/f noise below this, Hz (0: white only)", 0.0, 100.0),
        "range_g": Param(0.0, "full scale ± g: the output clips there (0: no clipping)", 0.0, 1000.0),
        "adc_bits": Param(0, "ADC resolution over ± range_g (0: not quantised)", 0, 32),
        "clock_ppm": Param(0.0, "sample clock error: runs (1 + ppm·1e-6) × nominal", -1e4, 1e4),
        "sample_rate_hz": Param(
            1000.0, "nominal output rate, Hz (resampled from the world's)", 100.0, 20000.0
        ),
        "faults": Param("", "fault injection for tests: JSON list (sensor_nodes.faults)"),
        "stuck_samples": Param(50, "this many identical samples in a row = a stuck channel", 3),
        "subscribers": Param(0, "hold output until this many subscribers matched (0: never wait)", 0),
        "stream": Param(
            False,
            "a traffic stream: publish the loud episodes (/bridge/sensor/<id>/episodes) instead of"
            " per-pass departures",
        ),
        "wait_for_subscribers_s": Param(10.0, "…at most this long, s", 0.0),
        "give_up_unmatched": Param(
            False,
            "exit 75 (graph incomplete) if the subscribers have not matched wait_for_subscribers_s"
            " after activation, nothing published: the launcher starts it again (new links)",
        ),
        "host_dir": Param(
            "",
            "--secure: this host's key directory (host.pem, host.key): announce the host on"
            " /scour/identity, signed, for the locator to check against the CA and CRL",
        ),
    },
    "scour_locator": {
        "bridge_file": Param("", BRIDGE_FILE_DOC),
        "baseline_passes": Param(3, "healthy passes (a stream: M1 windows) that make the baseline", 2),
        "stream": Param(
            False,
            "a traffic stream: find the free-vibration windows from the sensors' episodes"
            " (locator_node.occupancy) instead of per-pass departures",
        ),
        "window_s": Param(32.0, "free vibration taken after each departure, s", 2.0, 600.0),
        "method": Param("pencil", "pencil (parametric) or fft", choices=("pencil", "fft")),
        "false_alarm_rate": Param(
            0.001, "target probability that a healthy pass alarms; sets the threshold", 1e-12, 0.499
        ),
        "persist": Param(1, "consecutive alarming passes before an alert", 1, 100),
        "location_log10_odds": Param(
            1.0,
            "name a support set only at 10^this to 1 against its runner-up (else: location undetermined)",
            0.0,
            50.0,
        ),
        "baseline_file": Param("", "load the baseline from here if it exists"),
        "save_baseline_file": Param("", "save the baseline here once learnt"),
        "departure_grace_s": Param(2.0, "wait this long for the other sensors' departures, s", 0.0, 60.0),
        "offline_after_s": Param(
            5.0, "a sensor silent this long (wall clock) while others talk is offline, s", 0.5, 3600.0
        ),
        "stuck_samples": Param(50, "this many identical samples in a row = a stuck channel", 3),
        "departure_source": Param(
            "accelerometers",
            "where windows start: the sensors' own departures, or the axle detector's",
            choices=("accelerometers", "axle"),
        ),
        "compensation": Param(
            "none",
            "learn each frequency against the bridge's thermometers (/bridge/temperature/*):"
            " hinge-lag (default of site scenarios), pca, or none (the plain baseline)",
            choices=("none", "hinge-lag", "pca"),
        ),
        "thermometer_max_age_s": Param(
            3600.0,
            "with a compensation, a window whose newest thermometer reading is older than this"
            " (sim time) is not decided, s",
            1.0,
            1e6,
        ),
        "alert_key": Param(
            "", "sign every alert with this Ed25519 key (alert.key, 0600; '': alerts go out unsigned)"
        ),
        "alert_signer": Param("", "the signer's name put on each alert (a name in alert_signers.json)"),
        "trust_dir": Param(
            "",
            "--secure: a directory with the network's ca.pem and crl.pem; every sensor must announce"
            " a host certificate that passes them (re-read when crl.pem changes), else it is offline",
        ),
    },
    "scour_axle": {
        "jitter_s": Param(0.002, "σ of each axle's timing error, s", 0.0, 1.0),
        "latency_s": Param(0.0, "constant delay of every axle report, s", 0.0, 1.0),
        "miss_rate": Param(0.0, "probability an axle is not seen", 0.0, 0.99),
        "seed": Param(0, "seed of the timing errors (per pass: seed × 100003 + pass)", 0),
        "sample_rate_hz": Param(
            1000.0, "rate the departure's sample_index counts at (the accelerometers')", 1.0
        ),
    },
    "scour_record": {
        "bag": Param("", "bag folder to create (must not exist or be empty)", required=True),
        "bridge_file": Param("", BRIDGE_FILE_DOC),
        "discovery_period_s": Param(0.2, "how often to look for new topics, s", 0.01, 60.0),
        "chunk_size": Param(256 * 1024, "MCAP chunk size, bytes", 1024, 1 << 30),
        "alert_signers": Param(
            "",
            "the trusted alert signers (alert_signers.json): each alert is verified and every"
            " unsigned or bad one flagged in the bag's metadata ('': all are flagged unverified)",
        ),
    },
    "scour_replay": {},
    "scour_foxglove": {
        "host": Param("127.0.0.1", "address the Foxglove WebSocket server binds (loopback unless told)"),
        "port": Param(8765, "its port (0: any free one, logged)", 0, 65535),
        "bridge_file": Param("", BRIDGE_FILE_DOC),
    },
}


def kind_of(node_name: str) -> str | None:
    """The table entry of a node name as the launcher sets it (``scour_sensor_S2`` → scour_sensor)."""
    if node_name in NODES:
        return node_name
    if node_name.startswith("scour_sensor_"):
        return "scour_sensor"
    return None


def declare(node: Any, kind: str) -> dict[str, Any]:
    """Declare the node's parameters from the table and return their checked values (ParamError
    naming ``node.parameter`` for a bad one)."""
    from rcl_interfaces.msg import ParameterDescriptor

    values = {}
    for name, spec in NODES[kind].items():
        # Dynamic typing: rcl would refuse ``snr: 10`` for a double; the table's check coerces it.
        descriptor = ParameterDescriptor(description=spec.doc, dynamic_typing=True)
        node.declare_parameter(name, spec.default, descriptor)
        values[name] = spec.check(f"{node.get_name()}.{name}", node.get_parameter(name).value)
    return values


def validate_params(data: Any, where: str = "params") -> None:
    """A ROS params document (``node: {ros__parameters: {...}}``) against the table."""
    if data is None:
        return
    if not isinstance(data, dict):
        raise ParamError(f"{where}: expected a mapping of node names")
    for node_name, body in data.items():
        kind = "*" if node_name in ("/**", "**") else kind_of(str(node_name))
        if kind is None:
            raise ParamError(
                f"{where}: {node_name}: unknown node "
                f"(known: {', '.join(sorted(NODES))}, scour_sensor_S1..S4, /**)"
            )
        if not isinstance(body, dict) or set(body) - {"ros__parameters"}:
            raise ParamError(f"{where}: {node_name}: expected one key, ros__parameters")
        params = body.get("ros__parameters") or {}
        if not isinstance(params, dict):
            raise ParamError(f"{where}: {node_name}.ros__parameters: expected a mapping")
        for key, value in params.items():
            field = f"{node_name}.{key}"
            if kind == "*":
                specs = [NODES[k][key] for k in NODES if key in NODES[k]] + (
                    [COMMON[key]] if key in COMMON else []
                )
                if not specs:
                    raise ParamError(f"{where}: {field}: unknown parameter for every node")
                for spec in specs:
                    spec.check(f"{where}: {field}", value)
                continue
            found = NODES[kind].get(key) or COMMON.get(key)
            if found is None:
                known = ", ".join(sorted(NODES[kind]))
                raise ParamError(f"{where}: {field}: unknown parameter (known: {known})")
            found.check(f"{where}: {field}", value)


def read_params_file(path: str | Path) -> Any:
    """The params document as YAML gives it (ParamError if unreadable)."""
    try:
        return yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise ParamError(f"{path}: cannot read: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ParamError(f"{path}: not valid YAML: {exc}") from None


def validate_params_file(path: str | Path) -> None:
    validate_params(read_params_file(path), str(path))
