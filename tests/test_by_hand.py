"""Issue 16: the committed sample bag cannot go stale, and the graph started by hand (the README's
quick start: `scourwatch run --print-commands`) gives the alert `scourwatch run` recorded in it.

One chain of equalities on the sample scenario: recorded by `make sample-bag` (`scourwatch run`)
== replayed through the graph from the bag's raw topics == started node by node from a shell.
"""

from __future__ import annotations

import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed for graph tests")
pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")

from msgs_schema.records import Alert
from scourwatch.bag.rosbag2 import decoded

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "bags" / "sample"
SCENARIO = ROOT / "bags" / "sample_scenario.yaml"
PARAMS = ROOT / "bags" / "sample_params.yaml"
SCOURWATCH = [sys.executable, "-m", "scourwatch"]
_DOMAIN = [85 + os.getpid() % 10]


def domain() -> str:
    _DOMAIN[0] += 1
    return str(_DOMAIN[0] % 100 + 1)


def recorded_alerts() -> list[Alert]:
    return [Alert.from_msg(m) for _, m in decoded(SAMPLE, ["/scour/alerts"])]


def same_alerts(got: list[Alert], want: list[Alert]) -> None:
    assert [(a.pass_id, a.location, a.supports) for a in got] == [
        (a.pass_id, a.location, a.supports) for a in want
    ]
    for x, y in zip(got, want, strict=True):
        assert x.sensors_used == y.sensors_used
        assert x.confidence == pytest.approx(y.confidence, abs=1e-9)
        for s, d in y.depths_m.items():
            assert x.depths_m[s] == pytest.approx(d, rel=1e-9)
        for mode, v in y.shifts_percent.items():
            assert x.shifts_percent[mode] == pytest.approx(v, rel=1e-9, abs=1e-12)


def test_the_committed_sample_bag_has_an_alert_and_its_replay_gives_the_same(tmp_path):
    want = recorded_alerts()
    assert want, "the sample bag records no alert (make sample-bag)"
    assert want[-1].supports == ["pier"]  # the sample scenario scours the pier by 5 m
    out = tmp_path / "replayed.json"
    cmd = [*SCOURWATCH, "run", "--scenario", str(SCENARIO), "--params", str(PARAMS), "--replay", str(SAMPLE),
           "--rate", "10", "--alerts-json", str(out), "--domain-id", domain(), "--timeout", "120",
           "--log-dir", str(out.with_suffix(".logs"))]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    same_alerts([Alert.from_json(a) for a in json.loads(out.read_text())], want)


def test_the_graph_started_by_hand_gives_the_alert_scourwatch_run_recorded(tmp_path):
    d = domain()
    script = subprocess.run(
        [*SCOURWATCH, "run", "--scenario", str(SCENARIO), "--params", str(PARAMS), "--domain-id", d,
         "--log-dir", str(tmp_path / "logs"), "--print-commands"],
        capture_output=True, text=True, timeout=120, check=True,
    ).stdout  # fmt: skip
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    procs: dict[str, subprocess.Popen] = {}
    name = ""
    for line in script.splitlines():
        if line.startswith("export "):
            key, _, value = line[len("export ") :].partition("=")
            env[key] = shlex.split(value)[0] if value else ""
        elif line.startswith("# "):
            name = line[2:].strip()
        elif line.strip() and line != "wait":
            assert line.endswith(" &")
            log = (tmp_path / f"{name}.log").open("w")
            argv = shlex.split(line[:-2])
            procs[name] = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=env)
    assert set(procs) == {"scour_sensor_S1", "scour_sensor_S2", "scour_sensor_S3", "scour_sensor_S4",
                          "scour_locator", "scour_sim"}  # fmt: skip
    assert list(procs)[-1] == "scour_sim"  # producers last
    try:
        assert procs["scour_sim"].wait(timeout=240) == 0, (tmp_path / "scour_sim.log").read_text()
        want = recorded_alerts()
        echo = subprocess.run(
            [*SCOURWATCH, "echo", "/scour/alerts", "--count", str(len(want)), "--timeout", "120",
             "--domain-id", d],
            capture_output=True, text=True, timeout=200, env=env,
        )  # fmt: skip
        assert echo.returncode == 0, echo.stderr + (tmp_path / "scour_locator.log").read_text()
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        deadline = time.monotonic() + 30
        for p in procs.values():
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
    docs = [doc for doc in yaml.safe_load_all(echo.stdout) if doc]

    class Msg:  # the echoed YAML read back as the message's attributes
        def __init__(self, d: dict) -> None:
            for k, v in d.items():
                setattr(self, k, Msg(v) if isinstance(v, dict) else v)

    same_alerts([Alert.from_msg(Msg(doc)) for doc in docs], want)
