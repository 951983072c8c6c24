"""Issue 16: every node answers --help from the one parameter table, and a command line it cannot
start from is one line naming the problem (exit 2), never a traceback or a silent default."""

from __future__ import annotations

import subprocess
import sys

import pytest

from msgs_schema.params import NODES, ParamError
from scour_ros.node_args import PROGRAMS, ArgsError, check, help_text, parse
from tests.support.paths import ROOT

THREE_SPAN = ROOT / "bridges" / "three_span_instrumented.yaml"

MODULES = {
    "scour_sim": "scour_sim_node.node",
    "scour_sensor": "sensor_nodes.node",
    "scour_locator": "locator_node.node",
    "scour_record": "scourwatch.bag.recorder",
}


@pytest.mark.parametrize("kind", sorted(PROGRAMS))
def test_help_lists_every_parameter_of_the_table_with_type_and_default(kind):
    text = help_text(kind)
    for name, spec in NODES[kind].items():
        assert f"  {name} (" in text and spec.doc.split()[0] in text
    assert "examples:" in text and PROGRAMS[kind] in text


def test_sensor_help_states_the_range_and_choices():
    text = help_text("scour_sensor")
    assert "sensor_id (string, default 'S1')" in text and "the paper's: S1..S4" in text
    assert "bridge_file (string, default '')" in text  # a bridge file's sensors are its own
    assert "snr (double, default 10.0, 1e-06 ≤ snr ≤ 1e+12)" in text


@pytest.mark.parametrize(
    ("kind", "argv", "message"),
    [
        ("scour_sensor", ["--ros-args", "-p", "sensorid:=S2"], "-p sensorid: unknown parameter of"),
        ("scour_sensor", ["--ros-args", "-p", "snr:=loud"], "-p snr = 'loud': must be a number"),
        ("scour_sensor", ["--ros-args", "-p", "sensor_id:=S9"], "choose one of S1, S2, S3, S4"),
        (
            "scour_sensor",
            ["--ros-args", "-p", "sensor_id:=S6", "-p", f"bridge_file:={THREE_SPAN}"],
            "choose one of S1, S2, S3, S4, S5 (the bridge's sensors)",
        ),
        (
            "scour_sensor",
            ["--ros-args", "-p", "bridge_file:=/no/b.yaml"],
            "-p bridge_file: /no/b.yaml: cannot read",
        ),
        ("scour_sensor", ["--ros-args", "--params-file", "/nonexistent/p.yaml"], "no such file"),
        ("scour_sim", [], "scenario_file is required"),
        ("scour_record", ["--ros-args", "-p", "bag:="], "bag is required"),
        ("scour_locator", ["--scenaro", "x.yaml"], "unexpected argument '--scenaro'"),
        ("scour_locator", ["--ros-args", "-p", "persist"], "expected NAME:=VALUE"),
    ],
)
def test_bad_command_lines_are_named(kind, argv, message):
    with pytest.raises((ArgsError, ParamError), match=None) as exc:
        check(kind, argv)
    assert message in str(exc.value)


def test_a_bridge_files_own_sensor_is_taken():
    _, argv = check("scour_sensor", ["--ros-args", "-p", "sensor_id:=S5", "-p", f"bridge_file:={THREE_SPAN}"])
    assert argv[-1] == "__node:=scour_sensor_S5"


def test_an_integer_for_a_double_is_handed_to_rcl_as_a_double_and_a_sensor_named_by_its_id():
    _, argv = check("scour_sensor", ["--ros-args", "-p", "snr:=10", "-p", "sensor_id:=S2"])
    assert "snr:=10.0" in argv and "snr:=10" not in argv
    assert argv[-3:] == ["--ros-args", "-r", "__node:=scour_sensor_S2"]
    # An explicit name is kept.
    _, argv = check("scour_sensor", ["--ros-args", "-r", "__node:=mine", "-p", "sensor_id:=S2"])
    assert "__node:=scour_sensor_S2" not in argv


def test_a_params_file_is_checked_for_the_node_it_names(tmp_path):
    p = tmp_path / "p.yaml"
    p.write_text("scour_sensor_S3:\n  ros__parameters:\n    snr: 20\n    sensorid: S1\n")
    with pytest.raises(ParamError, match=r"scour_sensor_S3\.sensorid: unknown parameter"):
        check("scour_sensor", ["--ros-args", "--params-file", str(p)])
    p.write_text("scour_sim:\n  ros__parameters:\n    scenario_file: s.yaml\n")
    args, _ = check("scour_sim", ["--ros-args", "--params-file", str(p)])  # required one given by the file
    assert args.params_files == [p]


def test_parse_keeps_rcl_flags_it_does_not_check():
    args = parse(["--ros-args", "--log-level", "debug", "-p", "seed:=3", "--", "-h"])
    assert args.params == {"seed": 3} and args.help


@pytest.mark.parametrize("kind", sorted(MODULES))
def test_entry_points_answer_help_and_refuse_bad_parameters_without_a_traceback(kind):
    run = [sys.executable, "-m", MODULES[kind]]
    ok = subprocess.run([*run, "--help"], capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0 and ok.stdout.startswith(f"usage: {PROGRAMS[kind]}")
    bad = [*run, "--ros-args", "-p", "no_such:=1"]
    bad = subprocess.run(bad, capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [
        f"{PROGRAMS[kind]}: error: -p no_such: unknown parameter of {kind} (known: "
        + ", ".join(sorted({*NODES[kind], "stats_file", "use_sim_time", "autostart"}))
        + ")"
    ]
