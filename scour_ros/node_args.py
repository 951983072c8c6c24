"""A node's command line checked before rclpy sees it: ``--help`` from the parameter table, and one
clear line (exit 2) for an unknown parameter, a value of the wrong type, a missing params file.

rclpy alone would start ``scour-sensor --help`` as sensor S1, silently ignore ``-p sensorid:=S2``,
throw a type exception at ``-p snr:=10`` and an rcl traceback at a missing ``--params-file``.
Pure Python (no rclpy): the launcher's own checks and the tests use it without DDS.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from bridge_model.errors import UserError
from msgs_schema import params
from msgs_schema.params import NODES, Param, ParamError

PROGRAMS: dict[str, str] = {
    "scour_sim": "scour-sim",
    "scour_sensor": "scour-sensor",
    "scour_axle": "scour-axle",
    "scour_locator": "scour-locator",
    "scour_record": "scour-record",
    "scour_foxglove": "scour-foxglove",
}
"""Entry point of each node kind (pyproject's ``[project.scripts]``)."""

SUMMARIES: dict[str, str] = {
    "scour_sim": "the vehicle–bridge–soil simulator: publishes S1–S4's clean lateral accelerations "
    "(/bridge/raw/*), /clock and the truth of every pass",
    "scour_sensor": "one accelerometer: adds its noise to /bridge/raw/<id>, republishes on "
    "/bridge/sensor/<id> and detects from its own signal when the vehicle has left the bridge",
    "scour_axle": "an axle detector at the deck ends (off by default): counts axles in and out on "
    "/bridge/raw/axles and publishes the departure (the deck empty again) on /bridge/sensor/AX/departure",
    "scour_locator": "buffers free vibration after each departure, tracks M1, M4, M5, M6 against a "
    "learnt baseline and publishes /scour/alerts (transient local: a late subscriber still gets them)",
    "scour_record": "records every topic of the contract to an MCAP bag (rosbag2 layout)",
    "scour_foxglove": "serves the graph's topics live to Foxglove over its WebSocket protocol",
}

EXAMPLES: dict[str, list[str]] = {
    "scour_sim": ["scour-sim --ros-args -p scenario_file:=scenarios/default.yaml -p use_sim_time:=false"],
    "scour_sensor": [
        "scour-sensor --ros-args -p sensor_id:=S2 -p seed:=1",
        "scour-sensor --ros-args --params-file my_params.yaml -p sensor_id:=S3",
    ],
    "scour_axle": ["scour-axle --ros-args -p jitter_s:=0.005 -p seed:=1"],
    "scour_locator": ["scour-locator --ros-args -p baseline_passes:=3 -p save_baseline_file:=baseline.json"],
    "scour_record": ["scour-record --ros-args -p bag:=out/my_bag"],
    "scour_foxglove": ["scour-foxglove --ros-args -p port:=8765"],
}


class ArgsError(UserError, ValueError):
    """A command line the node cannot start from; the message names what is wrong."""


@dataclass
class NodeArgs:
    """What the command line asks of a node, parsed without rclpy."""

    params: dict[str, Any] = field(default_factory=dict)
    """``-p NAME:=VALUE`` values as YAML reads them (the last one wins, as in rcl)."""
    params_files: list[Path] = field(default_factory=list)
    node_name: str | None = None
    """From ``-r __node:=NAME`` (None: the node's own default)."""
    help: bool = False
    other: list[str] = field(default_factory=list)
    """Arguments outside ``--ros-args`` other than -h/--help."""


_VALUE_FLAGS = {"--log-level", "--log-file-name", "-e", "--enclave", "--log-config-file"}
"""rcl flags that take one value (passed through unchecked)."""


def parse(argv: Sequence[str]) -> NodeArgs:
    """Split a node's argv (without the program) into what the checks need."""
    out = NodeArgs()
    it = iter(argv)
    in_ros = False
    for tok in it:
        if tok == "--ros-args":
            in_ros = True
            continue
        if in_ros and tok == "--":
            in_ros = False
            continue
        if not in_ros:
            if tok in ("-h", "--help"):
                out.help = True
            else:
                out.other.append(tok)
            continue
        if tok in ("-p", "--param"):
            item = next(it, None)
            if item is None or ":=" not in item:
                raise ArgsError(f"{tok} {item or ''}: expected NAME:=VALUE")
            name, value = item.split(":=", 1)
            try:
                out.params[name] = yaml.safe_load(value) if value != "" else ""
            except yaml.YAMLError:
                out.params[name] = value
        elif tok == "--params-file":
            item = next(it, None)
            if item is None:
                raise ArgsError("--params-file: expected a file")
            out.params_files.append(Path(item))
        elif tok in ("-r", "--remap"):
            item = next(it, None)
            if item is None or ":=" not in item:
                raise ArgsError(f"{tok} {item or ''}: expected FROM:=TO")
            src, dst = item.split(":=", 1)
            if src in ("__node", "__name"):
                out.node_name = dst
        elif tok in _VALUE_FLAGS:
            next(it, None)
        elif tok in ("-h", "--help"):
            out.help = True
    return out


def table(kind: str) -> dict[str, Param]:
    """Every parameter a node of this kind takes: its own and the common ones."""
    return {**NODES[kind], **params.COMMON}


def _section(doc: Any, node_name: str) -> dict[str, Any]:
    """What a params document gives the node of this name (``/**`` first, its own section over it)."""
    merged: dict[str, Any] = {}
    if isinstance(doc, dict):
        for key in ("/**", "**", node_name, "/" + node_name):
            body = doc.get(key)
            if isinstance(body, dict) and isinstance(body.get("ros__parameters"), dict):
                merged.update(body["ros__parameters"])
    return merged


def check(kind: str, argv: Sequence[str]) -> tuple[NodeArgs, list[str]]:
    """The parsed command line and the argv to hand rclpy: values that a double takes as an
    integer written as doubles, a sensor named after its ``sensor_id`` unless renamed. ArgsError
    (ParamError) for anything the node could not start from."""
    args = parse(argv)
    if args.help:
        return args, list(argv)
    if args.other:
        raise ArgsError(
            f"unexpected argument {args.other[0]!r} (node parameters go after --ros-args as "
            f"-p NAME:=VALUE; see {PROGRAMS[kind]} --help)"
        )
    specs = table(kind)
    node_name = args.node_name or kind
    given: dict[str, Any] = {}
    for path in args.params_files:
        if not path.is_file():
            raise ArgsError(f"--params-file {path}: no such file")
        doc = params.read_params_file(path)
        params.validate_params(doc, str(path))
        given.update(_section(doc, node_name))
    for name, value in args.params.items():
        spec = specs.get(name)
        if spec is None:
            raise ArgsError(f"-p {name}: unknown parameter of {kind} (known: {', '.join(sorted(specs))})")
        given[name] = spec.check(f"-p {name}", value)
    # rcl refuses an integer for a double parameter: hand it the double (the table's check passed).
    out = list(argv)
    for i, tok in enumerate(out[:-1]):
        if tok in ("-p", "--param") and ":=" in out[i + 1]:
            name = out[i + 1].split(":=", 1)[0]
            if isinstance(given.get(name), float) and type(specs[name].default) is float:
                out[i + 1] = f"{name}:={given[name]!r}"
    for name, spec in specs.items():
        if spec.required and not given.get(name):
            raise ArgsError(f"{name} is required: {spec.doc} (-p {name}:=…; see {PROGRAMS[kind]} --help)")
    if kind == "scour_sensor":
        _check_sensor_of_bridge(given)
    if kind == "scour_sensor" and args.node_name is None and "sensor_id" in given:
        # Four sensors started by hand must not all be called scour_sensor.
        out += ["--ros-args", "-r", f"__node:=scour_sensor_{given['sensor_id']}"]
    return args, out


def _check_sensor_of_bridge(given: dict[str, Any]) -> None:
    """A sensor's name must be one of its bridge's sensors (the bridge file's, else S1–S4)."""
    from bridge_model.bridge_file import sensor_names
    from bridge_model.config import ConfigError

    try:
        names = sensor_names(given.get("bridge_file", ""))
    except ConfigError as exc:
        raise ArgsError(f"-p bridge_file: {exc}") from None
    sensor = given.get("sensor_id", "S1")
    if sensor not in names:
        raise ArgsError(f"-p sensor_id = {sensor!r}: choose one of {', '.join(names)} (the bridge's sensors)")


def _kind_name(spec: Param) -> str:
    return {bool: "bool", int: "integer", float: "double", str: "string"}[type(spec.default)]


def help_text(kind: str) -> str:
    """``--help`` of a node: what it does, every parameter (type, default, range, meaning), examples."""
    prog = PROGRAMS[kind]
    lines = [
        f"usage: {prog} [--ros-args [-p NAME:=VALUE]... [--params-file FILE] [-r __node:=NAME]]",
        "",
        textwrap.fill(f"{prog}: {SUMMARIES[kind]}.", 100),
        "",
        "parameters (-p NAME:=VALUE, or a params file's ros__parameters):",
    ]
    for name, spec in table(kind).items():
        rng = ""
        if spec.choices:
            rng = f", one of {'/'.join(spec.choices)}"
        elif spec.low is not None or spec.high is not None:
            lo = "" if spec.low is None else f"{spec.low:g} ≤ "
            hi = "" if spec.high is None else f" ≤ {spec.high:g}"
            rng = f", {lo}{name}{hi}"
        default = "required" if spec.required else f"default {spec.default!r}"
        lines.append(f"  {name} ({_kind_name(spec)}, {default}{rng})")
        lines.append(textwrap.indent(textwrap.fill(spec.doc, 92), "      "))
    lines += ["", "examples:", *(f"  {e}" for e in EXAMPLES[kind])]
    lines += [
        "",
        "DDS stays on this host unless ROS_AUTOMATIC_DISCOVERY_RANGE or a Fast DDS profile says"
        " otherwise; ROS_DOMAIN_ID is honoured (see `scourwatch env`).",
    ]
    return "\n".join(lines)


__all__ = ["ArgsError", "NodeArgs", "ParamError", "check", "help_text", "parse", "table"]
