"""The node graph as real processes over DDS on localhost (a unique domain per test)."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bridge_model.names import SUPPORTS
from tests.support.graph import DATA, SCOURWATCH, domain, env, run, when_logged
from tests.support.needs import require
from tests.support.paths import ROOT

rclpy = pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed for graph tests")
pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")


def _rebased_depths_of_5m() -> dict[str, float]:
    """Per support: the depth that gives, under re-based soil, the shifts 5 m gives under the
    original soil (the least of its local mode's and M1's reading)."""
    import dataclasses

    from bridge_model.config import BridgeConfig
    from locator_node.bridge_plan import LOCAL_MODE
    from locator_node.depth import ShiftModel

    c = BridgeConfig()
    original = ShiftModel(c)
    rebased = ShiftModel(
        dataclasses.replace(c, factors=dataclasses.replace(c.factors, soil_profile="rebased"))
    )
    out = {}
    for i, s in enumerate(("lhs", "pier", "rhs")):
        shifts = original.shifts(tuple(5.0 if k == i else 0.0 for k in range(3)))
        out[s] = min(rebased.depth_from(s, m, shifts[m]) for m in (LOCAL_MODE[s], "M1"))
    return out


def test_scenarios_a_to_d_are_located_and_healthy_passes_are_not(tmp_path):
    """…and, issue 16, a user who joins after the first alert still gets it: `scourwatch echo`
    and the README's example subscriber (examples/alert_subscriber.py), both started once the
    locator has logged pass 4's alert, print it."""
    d = domain()
    late: dict[str, subprocess.Popen] = {}

    def join_late() -> None:
        e = {**env(), "ROS_DOMAIN_ID": d}
        late["echo"] = subprocess.Popen(
            [*SCOURWATCH, "echo", "/scour/alerts", "--count", "1", "--timeout", "120"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=e,
        )  # fmt: skip
        example = ROOT / "examples" / "alert_subscriber.py"
        late["example"] = subprocess.Popen(
            [sys.executable, str(example), "--count", "1"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=e,
        )  # fmt: skip

    when_logged(tmp_path / "logs" / "scour_locator.log", "ALERT pass 4", join_late)
    r, alerts = run(
        tmp_path, "graph_all_cases.yaml", "--params", str(DATA / "params_pace10.yaml"), domain_id=d
    )
    assert r.returncode == 0, r.stdout + r.stderr
    echo_out, echo_err = late["echo"].communicate(timeout=150)
    assert late["echo"].returncode == 0, echo_err
    assert "pass_id: 4\nlocation: 1\nlocation_name: lhs\nsupports:\n- lhs\n" in echo_out
    assert echo_out.rstrip().endswith("---")
    ex_out, ex_err = late["example"].communicate(timeout=150)
    assert ex_out.startswith("pass 4: scour at LHS abutment (lhs "), ex_out + ex_err
    by_pass = {a["pass"]: a for a in alerts}
    assert set(by_pass) == {4, 5, 6, 7}, by_pass
    rebased = _rebased_depths_of_5m()
    assert by_pass[4]["location"] == "lhs" and by_pass[4]["supports"] == ["lhs"]
    assert by_pass[5]["location"] == "pier" and by_pass[5]["supports"] == ["pier"]
    assert by_pass[6]["location"] == "rhs" and by_pass[6]["supports"] == ["rhs"]
    assert by_pass[7]["location"] == "several" and by_pass[7]["supports"] == ["lhs", "pier", "rhs"]
    for a in alerts:
        assert set(a) == {
            "pass",
            "location",
            "supports",
            "depths_m",
            "depth_sigma_m",
            "shifts_percent",
            "sensors_used",
            "confidence",
            "runner_up",
            "runner_up_log10_odds",
            "candidates",
            "undetermined",
            "stamp",
        }
        # Named at the locator's odds against the best set that leaves a named support unscoured
        # (5 m moves its local mode by 30–40 %: no rival comes near).
        assert a["candidates"] == [] and a["undetermined"] == ""
        assert a["runner_up_log10_odds"] is None or a["runner_up_log10_odds"] >= 1.0, a
        assert set(a["shifts_percent"]) == {"M1", "M4", "M5", "M6"}
        # 5 m everywhere it scoured, read back through the FE inversion. The locator does not know
        # the post-scour soil convention (healthy data cannot tell them apart), so its depth is
        # the two conventions' likelihood-weighted mean and σ carries their spread. Bounds from the
        # design model under each convention, computed here: the same shifts come from 5 m under
        # the original soil (the sim's) and from `rebased[s]` under re-based soil, so the depth
        # lies between the two (± 0.25 m, the grid's half-step) and σ is at most half their
        # distance (± 0.25 m). (It was |d − 5| ≤ max(2σ, 0.25) with σ up to 1 m: it passed anywhere.)
        assert set(a["depths_m"]) == set(a["supports"])
        for s, d in a["depths_m"].items():
            sigma = a["depth_sigma_m"][s]
            lo = rebased[s] - 0.25
            assert lo <= d <= 5.25 and 0 < sigma <= (5.0 - rebased[s]) / 2 + 0.25, (s, d, sigma, rebased[s])
    assert by_pass[5]["shifts_percent"]["M6"] == pytest.approx(-14.4, abs=1.0)
    assert "ALERT pass 5: scour at pier" in r.stdout
    # Every block the sim published reached the sensor nodes and, through them, the locator.
    stats = {p.stem: json.loads(p.read_text()) for p in (tmp_path / "stats").glob("*.json")}
    sim = stats["scour_sim"]["published"]
    for s in ("S1", "S2", "S3", "S4"):
        n = sim[f"/bridge/raw/{s}"]
        assert n > 0
        assert stats[f"scour_sensor_{s}"]["received"][f"/bridge/raw/{s}"] == n
        assert stats[f"scour_sensor_{s}"]["published"][f"/bridge/sensor/{s}"] == n
        assert stats["scour_locator"]["received"][f"/bridge/sensor/{s}"] == n
    assert stats["scour_locator"]["windows"] == 8


def test_healthy_only_scenario_raises_no_alert(tmp_path):
    r, alerts = run(tmp_path, "graph_healthy.yaml")
    assert r.returncode == 0, r.stdout + r.stderr
    assert alerts == []
    assert "6/6 passes processed, 0 alert(s)" in r.stdout


def test_sigint_stops_the_graph_quickly_without_traceback(tmp_path):
    cmd = [*SCOURWATCH, "run", "--scenario", str(DATA / "graph_healthy.yaml"), "--domain-id", domain(),
           "--log-dir", str(tmp_path / "logs")]  # fmt: skip
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env())
    time.sleep(8.0)
    assert p.poll() is None, p.communicate()
    t0 = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=15)
    assert time.monotonic() - t0 < 5.0
    assert p.returncode == 130
    assert "Traceback" not in out + err
    logs = "".join(f.read_text() for f in (tmp_path / "logs").glob("*.log"))
    assert "Traceback" not in logs
    # No node outlives the launcher.
    time.sleep(0.5)
    ps = subprocess.run(["pgrep", "-f", str(tmp_path / "logs")], capture_output=True, text=True)
    assert ps.stdout.strip() == ""


def test_bad_scenario_is_refused_before_anything_starts(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("passes:\n  - {speed_kmh: 30, road_class: Q}\n")
    r = subprocess.run(
        [*SCOURWATCH, "run", "--scenario", str(bad)], capture_output=True, text=True, env=env()
    )
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "passes[0]: road_class = 'Q'" in r.stderr
    r = subprocess.run(
        [*SCOURWATCH, "run", "--scenario", str(tmp_path / "none.yaml")], capture_output=True, text=True
    )
    assert r.returncode == 2 and "cannot read scenario" in r.stderr


def _can_make_netns() -> str | None:
    if os.geteuid() != 0:
        return "needs root to create a network namespace"
    if not shutil.which("ip"):
        return "needs iproute2 (ip)"
    name = f"swprobe{os.getpid()}"
    r = subprocess.run(["ip", "netns", "add", name], capture_output=True, text=True)
    if r.returncode != 0:
        return f"cannot create a network namespace here: {r.stderr.strip()}"
    subprocess.run(["ip", "netns", "del", name], capture_output=True)
    return None


def test_nothing_leaves_the_host(tmp_path):
    """Run a scenario in a fresh namespace with loopback and a dummy link; the link sends nothing."""
    require(_can_make_netns())
    ns = f"swtest{os.getpid()}"

    def sh(*a: str) -> subprocess.CompletedProcess:
        return subprocess.run(["ip", "netns", "exec", ns, *a], capture_output=True, text=True, check=True)

    subprocess.run(["ip", "netns", "add", ns], check=True)
    try:
        sh("ip", "link", "set", "lo", "up")
        # A non-loopback link with an address (veth pair: this kernel has no dummy driver). IPv6 off,
        # so the kernel's own neighbour discovery cannot be mistaken for ours.
        sh("ip", "link", "add", "sw0", "type", "veth", "peer", "name", "sw1")
        for dev in ("sw0", "sw1"):
            sh("sysctl", "-qw", f"net.ipv6.conf.{dev}.disable_ipv6=1")
        sh("ip", "addr", "add", "10.213.7.1/24", "dev", "sw0")
        sh("ip", "link", "set", "sw0", "up")
        sh("ip", "link", "set", "sw1", "up")

        def tx_packets(dev: str) -> int:
            text = sh("cat", "/proc/net/dev").stdout
            line = next(ln for ln in text.splitlines() if ln.strip().startswith(f"{dev}:"))
            return int(line.split(":", 1)[1].split()[9])

        before = {d: tx_packets(d) for d in ("sw0", "sw1", "lo")}
        alerts = tmp_path / "alerts.json"
        cmd = ["ip", "netns", "exec", ns, *SCOURWATCH, "run", "--scenario", str(DATA / "graph_short.yaml"),
               "--params", str(DATA / "params_short.yaml"), "--alerts-json", str(alerts),
               "--domain-id", domain(), "--log-dir", str(tmp_path / "logs")]  # fmt: skip
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env())
        assert r.returncode == 0, r.stdout + r.stderr
        assert [a["location"] for a in json.loads(alerts.read_text())] == ["pier"]
        assert tx_packets("sw0") - before["sw0"] == 0
        assert tx_packets("sw1") - before["sw1"] == 0
        assert tx_packets("lo") - before["lo"] > 100  # the graph did talk, over loopback
    finally:
        subprocess.run(["ip", "netns", "del", ns], capture_output=True)


def _sockets_of(pids: set[int]) -> list[str]:
    """Local addresses of every UDP/TCP socket the processes hold (``ss``: bound or listening)."""
    out = []
    for flags in ("-lunpH", "-ltnpH", "-unpH", "-tnpH"):
        text = subprocess.run(["ss", flags], capture_output=True, text=True).stdout
        for line in text.splitlines():
            if any(f"pid={p}," in line for p in pids):
                out.append(line.split()[3])
    return out


def test_default_run_listens_on_loopback_only(tmp_path):
    """While the default graph runs, every socket of every node is bound to 127.0.0.0/8, or is the
    DDS discovery multicast group — and that group is joined on lo alone (/proc/net/igmp)."""
    require(None if shutil.which("ss") else "needs ss (iproute2)")
    logs = tmp_path / "logs"
    cmd = [*SCOURWATCH, "run", "--scenario", str(DATA / "graph_healthy.yaml"), "--domain-id", domain(),
           "--log-dir", str(logs)]  # fmt: skip
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env())
    try:
        # Every node up and talking: poll (a loaded machine starts seven Python processes slowly;
        # a fixed 10 s once caught them half up), at most 60 s.
        deadline = time.monotonic() + 60.0
        while True:
            time.sleep(2.0)
            assert p.poll() is None, p.communicate()
            ps = subprocess.run(["pgrep", "-f", str(logs)], capture_output=True, text=True).stdout
            pids = {p.pid, *(int(x) for x in ps.split())}
            pids |= {int(x) for x in subprocess.run(["pgrep", "-P", str(p.pid)], capture_output=True,
                                                      text=True).stdout.split()}  # fmt: skip
            addrs = _sockets_of(pids)
            if (len(pids) >= 7 and len(addrs) > 20) or time.monotonic() > deadline:
                break
        assert len(pids) >= 7 and len(addrs) > 20, (pids, addrs)
        for a in addrs:
            host = a.rsplit(":", 1)[0].strip("[]")
            assert host.startswith("127.") or host.startswith("239.255."), a
        igmp = Path("/proc/net/igmp").read_text().splitlines()
        device = ""
        for line in igmp[1:]:
            if not line.startswith("\t"):
                device = line.split()[1]
            elif line.split()[0] == "0100FFEF":  # 239.255.0.1, little-endian hex
                assert device == "lo", igmp
    finally:
        p.send_signal(signal.SIGINT)
        p.communicate(timeout=30)


@pytest.mark.parametrize(
    "scenario,truth",
    [("graph_truth_stiff.yaml", (1.2, 0.9)), ("graph_truth_soft.yaml", (0.8, 1.1))],
)
def test_a_bridge_unlike_its_design_model_is_learnt(tmp_path, scenario, truth):
    """Issue 12: soil and deck E off the design model (only the sim knows): M4–M6 identified on
    every pass (the learning bands find them, the learnt bands keep them), no healthy pass alarms,
    and the model update fits soil within 5 % and deck E within 2 % of the truth."""
    from scourwatch.bag.rosbag2 import decoded

    r, alerts = run(tmp_path, scenario, "--bag", str(tmp_path / "bag"))
    assert r.returncode == 0, r.stdout + r.stderr
    assert alerts == []
    modes = [m for _, m in decoded(tmp_path / "bag", ["/scour/modes"])]
    assert sorted(m.pass_id for m in modes) == list(range(6))
    for m in modes:
        valid = {(e.mode, e.sensor_id) for e in m.estimates if e.valid}
        assert {("M4", "S1"), ("M5", "S3"), ("M6", "S4")} <= valid, (m.pass_id, valid)
    truths = [m for _, m in decoded(tmp_path / "bag", ["/bridge/truth/bridge"])]
    assert [(t.soil_stiffness_factor, t.deck_e_factor) for t in truths] == [truth]
    stats = json.loads((tmp_path / "stats" / "scour_locator.json").read_text())
    fitted = stats["model_update"]["factors"]
    assert fitted["soil_stiffness_factor"] == pytest.approx(truth[0], rel=0.05)
    assert fitted["deck_E_factor"] == pytest.approx(truth[1], rel=0.02)
    log = (tmp_path / "logs" / "scour_locator.log").read_text()
    assert "model updated to the baseline: soil_stiffness ×" in log


def test_two_supports_scoured_together_are_located_with_three_baseline_passes(tmp_path):
    """Issue 12: every pair of supports at 2 m and at 3 m, each located as that pair, depths
    within 0.5 m, after a 3-pass baseline (the old per-support charge, a Student-t threshold at
    2 dof squared, ≈ 2000 χ², reported one support at a wrong depth)."""
    r, alerts = run(tmp_path, "graph_pairs.yaml")
    assert r.returncode == 0, r.stdout + r.stderr
    by_pass = {a["pass"]: a for a in alerts}
    want = {
        3: {"lhs": 2.0, "pier": 2.0},
        4: {"lhs": 2.0, "rhs": 2.0},
        5: {"pier": 2.0, "rhs": 2.0},
        6: {"lhs": 3.0, "pier": 3.0},
        7: {"lhs": 3.0, "rhs": 3.0},
        8: {"pier": 3.0, "rhs": 3.0},
    }
    assert set(by_pass) == set(want), by_pass
    for p, depths in want.items():
        a = by_pass[p]
        assert a["location"] == "several" and a["supports"] == sorted(depths, key=SUPPORTS.index), a
        for s, d in depths.items():
            assert a["depths_m"][s] == pytest.approx(d, abs=0.5), a


def test_mems_noise_in_ug_per_root_hz_with_the_axle_detector_locates_2m(tmp_path):
    """Issue 13: 20 µg/√Hz on every channel (±2 g, 20-bit, two clocks at ±50 ppm) and the deck-end
    axle detector dating departures: the eight baseline and three healthy passes raise nothing,
    2 m at the pier and at the RHS abutment are located there (depth within 0.5 m). The windows
    start at the axle detector's departures (within 10 ms of the truth: its jitter is 2 ms)."""
    from scourwatch.bag.rosbag2 import decoded

    r, alerts = run(tmp_path, "graph_density.yaml", "--bag", str(tmp_path / "bag"))
    assert r.returncode == 0, r.stdout + r.stderr
    by_pass = {a["pass"]: a for a in alerts}
    assert set(by_pass) == {11, 12}, alerts
    assert by_pass[11]["supports"] == ["pier"] and by_pass[11]["depths_m"]["pier"] == pytest.approx(
        2.0, abs=0.5
    )
    assert by_pass[12]["supports"] == ["rhs"] and by_pass[12]["depths_m"]["rhs"] == pytest.approx(
        2.0, abs=0.5
    )
    bag = tmp_path / "bag"
    truth = {m.pass_id: m.rear_leaves_s for _, m in decoded(bag, ["/bridge/truth/pass"])}
    deps = [m for _, m in decoded(bag, ["/bridge/sensor/AX/departure"])]
    assert sorted(d.pass_id for d in deps) == list(range(13))
    assert all(abs(d.departure_time_s - truth[d.pass_id]) < 0.01 for d in deps)
    crossings = [m for _, m in decoded(bag, ["/bridge/raw/axles"])]
    assert len(crossings) == 13 * 4  # two axles over two strips per pass, recorded
    modes = {m.pass_id: m for _, m in decoded(bag, ["/scour/modes"])}
    for p, m in modes.items():
        dep = next(d for d in deps if d.pass_id == p)
        assert m.window_start_s == pytest.approx(m.window_end_s - 32.0, abs=1e-6)
        assert (m.window_start_s - dep.header.stamp.sec - dep.header.stamp.nanosec * 1e-9) == pytest.approx(
            0, abs=2e-3
        )
    log = (tmp_path / "logs" / "scour_sensor_S2.log").read_text()
    assert "20 µg/√Hz → white noise σ 4.386e-03 m/s²; ±2 g, 20-bit, clock +50 ppm, 1000 Hz" in log
