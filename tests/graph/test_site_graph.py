"""Issue 14 through the graph: a fortnight of continental weather in 42 passes (a campaign written
as a scenario, ``scenarios/fortnight.yaml``), the thermometers on ``sensor_msgs/Temperature``, a
locator that learns its frequencies against them, pier scour from day 9 — end to end, in a bag
that an independent reader (``rosbags``) decodes."""

from __future__ import annotations

import json
import shlex
import subprocess
import sys

import numpy as np
import pytest

from tests.support.domains import fresh_domain

pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed for graph tests")
pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")

from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from msgs_schema.records import Alert
from scour_sim_node.site import site_readings
from scourwatch.graph.scenario import Scenario
from tests.support.paths import ROOT

FORTNIGHT = ROOT / "scenarios" / "fortnight.yaml"
SCOURWATCH = [sys.executable, "-m", "scourwatch"]


def test_the_committed_fortnight_is_what_its_command_writes(tmp_path):
    """The scenario's second line is the campaign command that wrote it: it cannot go stale."""
    command = FORTNIGHT.read_text().splitlines()[1].removeprefix("# scourwatch ")
    argv = shlex.split(command)
    k = argv.index("--write-scenario")
    argv[k + 1] = str(tmp_path / "again.yaml")
    subprocess.run([*SCOURWATCH, *argv], check=True, capture_output=True, cwd=ROOT, timeout=120)
    body = lambda p: p.read_text().splitlines()[2:]  # noqa: E731 — after the two header lines
    assert body(tmp_path / "again.yaml") == body(FORTNIGHT)


def test_a_fortnight_of_weather_through_the_graph(tmp_path):
    scenario = Scenario.from_yaml(FORTNIGHT)
    site = scenario.world.site
    assert site is not None
    first_scoured = next(i for i, p in enumerate(scenario.passes) if p.scour.pier > 0)
    bag, logs, out = tmp_path / "bag", tmp_path / "logs", tmp_path / "alerts.json"
    r = subprocess.run(
        [*SCOURWATCH, "run", "--scenario", str(FORTNIGHT), "--bag", str(bag), "--log-dir", str(logs),
         "--alerts-json", str(out), "--domain-id", fresh_domain()],
        capture_output=True, text=True, timeout=1500,
    )  # fmt: skip
    locator_log = (logs / "scour_locator.log").read_text() if (logs / "scour_locator.log").exists() else ""
    assert r.returncode == 0, r.stdout + r.stderr + locator_log[-3000:]
    alerts = [Alert.from_json(a) for a in json.loads(out.read_text())]
    # No alert while the bridge is healthy (the weather moves M1 by ≈ 0.2 % a day here, ten
    # times its scatter); the scour is alerted and no other support is ever named: an alert names
    # the pier alone, or (early, while M6 has barely moved) says the location is undetermined
    # between candidates that hold the pier. The pier is named within a day of the scour
    # starting, its depth within 0.5 m.
    assert alerts, r.stdout + locator_log[-3000:]
    assert min(a.pass_id for a in alerts) >= first_scoured, alerts
    named = [a for a in alerts if a.supports]
    assert {tuple(a.supports) for a in named} == {("pier",)}, alerts
    for a in alerts:
        assert a.supports or any("pier" in c for c in a.candidates), a
    first = min(named, key=lambda a: a.pass_id)
    assert first.pass_id <= first_scoured + 3  # within a day of the scour starting (3 passes a day)
    for a in named:
        truth = scenario.passes[a.pass_id].scour.pier
        assert abs(a.depths_m["pier"] - truth) <= 0.5, (a, truth)

    # The bag, read by rosbags: every thermometer reading the sim published, on both topics,
    # equal to the site's readings (seeded) up to the last pass.
    store = get_typestore(Stores.ROS2_JAZZY)
    temps: dict[str, list[tuple[float, float, float]]] = {"air": [], "deck": []}
    diagnostics = []
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic.startswith("/bridge/temperature/")]
        assert {c.msgtype for c in conns} == {"sensor_msgs/msg/Temperature"}
        for c, _, raw in reader.messages(connections=conns):
            m = store.deserialize_cdr(raw, c.msgtype)
            temps[m.header.frame_id].append(
                (m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, m.temperature, m.variance)
            )
        diag = [c for c in reader.connections if c.topic == "/diagnostics"]
        for c, _, raw in reader.messages(connections=diag):
            for st in store.deserialize_cdr(raw, c.msgtype).status:
                if st.name == "scour_locator":
                    diagnostics.append({kv.key: kv.value for kv in st.values})
    t, values = site_readings(site)
    last_start = scenario.passes[-1].day * 86_400.0  # type: ignore[operator]
    n = int(np.sum(t <= last_start + 1e-6))
    for name in ("air", "deck"):
        got = sorted(temps[name])
        assert len(got) == n, name
        assert np.allclose([g[0] for g in got], t[:n], atol=1e-6)
        assert np.array_equal([g[1] for g in got], values[name][:n])
        assert got[0][2] == pytest.approx(site.thermometers.variance_c2)
    # The training period, the fit and each mode's scatter on /diagnostics …
    fitted = [d for d in diagnostics if d.get("compensation") == "hinge-lag"]
    assert fitted, diagnostics[-1:]
    d = fitted[-1]
    assert int(d["compensation_training_windows"]) == scenario.baseline_passes
    lo, hi = (float(x) for x in d["compensation_training_days"].split(","))
    assert lo == pytest.approx(scenario.passes[0].day, abs=1e-3)
    assert hi == pytest.approx(scenario.passes[scenario.baseline_passes - 1].day, abs=1e-3)
    scatter = {k: float(v) for k, v in d.items() if k.endswith("_scatter_hz") and "/M1" in k}
    assert scatter and all(0 < v < 0.01 for v in scatter.values()), scatter
    # … and in the saved baseline, with its training windows (a restarted locator refits them).
    saved = json.loads((logs / "scour_locator.baseline.json").read_text())
    comp = saved["compensation"]
    assert comp["model"] == "hinge-lag" and len(comp["rows"]) == scenario.baseline_passes
    assert comp["fit"]["hinge_lag"]["S2/M1"]["scale_hz"] == pytest.approx(
        float(d["compensation_S2/M1_scatter_hz"]), rel=1e-3
    )
