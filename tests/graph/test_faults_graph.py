"""Issue 7 on the real process graph: injected sensor faults, a crashing node, bad parameter files."""

import glob
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from msgs_schema import contract
from tests.support.graph import DATA, SCOURWATCH, domain, env, run, when_logged
from tests.support.needs import require

pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed for graph tests")
pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")


def bag_messages(bag: Path, topic: str) -> list:
    from mcap_ros2.reader import read_ros2_messages

    return [m.ros_msg for m in read_ros2_messages(glob.glob(str(bag / "*.mcap"))[0], topics=[topic])]


def test_injected_faults_are_named_repaired_or_skipped_and_raise_no_false_alarm(tmp_path):
    """graph_faults.yaml: a gap, a NaN, a stuck and a clipped channel, a clock jump (healthy passes
    3-4); blocks out of order, a duplicate, a missed and a doubled departure (pier scour, pass 5);
    a sensor that crashes (pass 6). Outcome: one alert, pass 5 at the pier; every unrepairable
    fault named in its window's reason; the repaired ones noted; the crashed sensor restarted and
    reported offline meanwhile; every sensor and the locator on /diagnostics with their counts."""
    bag = tmp_path / "bag"
    r, alerts = run(
        tmp_path, "graph_faults.yaml", "--params", str(DATA / "params_faults.yaml"), "--bag", str(bag)
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert [(a["pass"], a["location"]) for a in alerts] == [(5, "pier")], alerts
    assert alerts[0]["depths_m"]["pier"] == pytest.approx(5.0, abs=0.25)
    assert alerts[0]["sensors_used"] == ["S1", "S2", "S3", "S4"]
    assert "scour_sensor_S2 exited with status 3; restart 1/3" in r.stderr
    assert "15/15 passes processed" in r.stdout

    reasons = {m.pass_id: (m.window_ok, m.reason) for m in bag_messages(bag, "/scour/modes")}
    assert all(reasons[p] == (True, "learning baseline") for p in (0, 1, 2))
    assert reasons[5] == (True, "")  # its faults were all repairable
    bad3, bad4 = reasons[3][1], reasons[4][1]
    assert "S1: gap: sample 9000 missing" in bad3 and "S2: non-finite sample 9500" in bad3
    assert "S2: clock jump of +0.500 s at sample 12000" in bad4
    assert "S3: stuck channel: 2000 identical samples from sample 12000" in bad4
    assert "S4: clipped at" in bad4
    assert "S2:" in reasons[6][1] and not reasons[6][0]  # the crash left a gap

    log = (tmp_path / "logs" / "scour_locator.log").read_text()
    for note in (
        "pass 5: S1: out-of-order block at sample 8000 (placed by index)",
        "pass 5: S1: duplicate block at sample 10000 (identical, dropped)",
        "pass 5: S4: departure reported twice (de-duplicated)",
        "pass 5: S4: second departure at sample 12000 ignored",
        "S2 offline (no data for",
        "S2 back online",
    ):
        assert note in log, note
    assert "Traceback" not in "".join(p.read_text() for p in (tmp_path / "logs").glob("*.log"))

    diag = {}
    for arr in bag_messages(bag, "/diagnostics"):
        for st in arr.status:
            diag.setdefault(st.name, []).append({kv.key: kv.value for kv in st.values} | {"_msg": st.message})
    loc = diag["scour_locator"][-1]
    assert {
        "windows",
        "windows_with_problems",
        "baseline",
        "offline",
        "S1_blocks",
        "S1_blocks_per_s",
        "S1_silent_s",
        "S1_last_departure",
    } <= set(loc)
    assert max(float(d["S1_blocks_per_s"]) for d in diag["scour_locator"]) > 10  # 40 blocks/s at 10×
    assert loc["baseline"] == "ready" and int(loc["windows_with_problems"]) >= 3  # 3, 4, 6 at least
    assert any(d["offline"] == "S2" for d in diag["scour_locator"])
    for s in ("S1", "S3", "S4"):
        last = diag[f"scour_sensor_{s}"][-1]
        assert {"blocks_in", "blocks_out", "blocks_per_s", "departures", "last_departure", "restarts"} <= set(
            last
        )
    assert any("stuck channel" in d["_msg"] for d in diag["scour_sensor_S3"])
    assert any("clipped" in d["_msg"] for d in diag["scour_sensor_S4"])
    assert any(d["restarts"] == "1" for d in diag["scour_sensor_S2"])
    assert {"passes_done", "blocks", "blocks_per_s"} <= set(diag["scour_sim"][-1])
    assert {"messages", "messages_per_s", "bytes"} <= set(diag["scour_record"][-1])

    # The bag holds every message each node's lives published (the crashed life's own black box).
    stats = [json.loads(p.read_text()) for p in (tmp_path / "stats").glob("*.json")]
    published: dict[str, int] = {}
    for st in stats:
        for topic, n in st["published"].items():
            published[topic] = published.get(topic, 0) + n
    for topic, n in published.items():
        # The recorder's own last status is written after it stops; flow reports are not recorded.
        if topic != "/diagnostics" and topic not in contract.unrecorded_topics():
            assert len(bag_messages(bag, topic)) == n, topic


def test_bad_params_file_is_refused_before_anything_starts(tmp_path):
    bag, logs = tmp_path / "bag", tmp_path / "logs"
    for text, field in [
        ("scour_locator:\n  ros__parameters:\n    method: bogus\n", "scour_locator.method = 'bogus'"),
        ("scour_locator:\n  ros__parameters:\n    persit: 2\n", "scour_locator.persit: unknown parameter"),
        ("scour_sensor_S1:\n  ros__parameters:\n    snr: fast\n", "scour_sensor_S1.snr = 'fast'"),
    ]:
        bad = tmp_path / "bad.yaml"
        bad.write_text(text)
        r = subprocess.run(
            [*SCOURWATCH, "run", "--scenario", str(DATA / "graph_short.yaml"), "--params", str(bad),
             "--bag", str(bag), "--log-dir", str(logs), "--domain-id", domain()],
            capture_output=True, text=True, env=env(), timeout=60,
        )  # fmt: skip
        assert r.returncode == 2 and field in r.stderr and r.stderr.count("\n") == 1, r.stderr
        assert not bag.exists() and not logs.exists()  # nothing started, no partial bag


def test_a_node_out_of_restarts_fails_the_run_and_is_named(tmp_path):
    """A locator that cannot start (its baseline file is corrupt) is restarted twice with back-off,
    then the run exits 1 naming it."""
    corrupt = tmp_path / "baseline.json"
    corrupt.write_text("{not json")
    params = tmp_path / "params.yaml"
    params.write_text(
        f"scour_locator:\n  ros__parameters:\n    window_s: 6.0\n    baseline_file: {corrupt}\n"
    )
    r, _ = run(tmp_path, "graph_short.yaml", "--params", str(params), "--max-restarts", "2", timeout=300)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "scour_locator exited with status 1; restart 1/2 in 0.5 s" in r.stderr
    assert "restart 2/2 in 1 s" in r.stderr
    assert "node(s) failed: scour_locator" in r.stderr
    assert (tmp_path / "logs" / "scour_locator.log").read_text().count("fatal") == 3


def _mount_tmpfs(path: Path, size: str) -> str | None:
    import os
    import shutil

    if os.geteuid() != 0 or not shutil.which("mount"):
        return "needs root and mount to make a small tmpfs"
    path.mkdir()
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True
    )
    return None if r.returncode == 0 else f"cannot mount a tmpfs here: {r.stderr.decode().strip()}"


def test_disk_full_stops_the_recording_cleanly_and_the_bag_stays_readable(tmp_path):
    """The bag on a 512 KiB tmpfs: the recorder stops while it can still close the bag, says so on
    /diagnostics and the run's stderr (exit 1), the graph still processes every pass, and what was
    written is a valid bag that rosbags reads to the end."""
    small = tmp_path / "small"
    require(_mount_tmpfs(small, "512k"))
    try:
        params = tmp_path / "params.yaml"
        params.write_text(
            "scour_locator:\n  ros__parameters:\n    window_s: 6.0\n"
            "scour_record:\n  ros__parameters:\n    chunk_size: 32768\n"
        )
        bag = small / "bag"
        r, alerts = run(tmp_path, "graph_short.yaml", "--params", str(params), "--bag", str(bag))
        assert r.returncode == 1, r.stdout + r.stderr
        assert "scour_record: write failed (ENOSPC: disk nearly full" in r.stderr
        assert "the recording stopped early" in r.stderr
        assert "3/3 passes processed, 1 alert(s)" in r.stdout and alerts[0]["location"] == "pier"
        log = (tmp_path / "logs" / "scour_record.log").read_text()
        assert "stopping the recording, the bag stays readable" in log and "Traceback" not in log
        check = subprocess.run([*SCOURWATCH, "bag", "check", str(bag)], capture_output=True, text=True)
        assert check.returncode == 0, check.stdout + check.stderr
        from rosbags.rosbag2 import Reader

        with Reader(bag) as reader:
            n, expected = sum(1 for _ in reader.messages()), reader.message_count
        assert n > 100 and n == expected
    finally:
        subprocess.run(["umount", str(small)], capture_output=True)


def test_seeded_fault_soak_has_no_false_alarm_no_lost_crash_and_a_complete_bag(tmp_path):
    """`scourwatch soak`: 20 passes of a healthy bridge, 15 random sensor faults (seed 1: every kind,
    two crashes). It checks itself — zero alerts, every crash restarted, no node failed, every
    message each node's lives published is in the bag — and exits 0 only if all hold."""
    out = tmp_path / "soak"
    r = subprocess.run(
        [*SCOURWATCH, "soak", "--passes", "20", "--seed", "1", "--out", str(out), "--domain-id", domain()],
        capture_output=True, text=True, env=env(), timeout=600,
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    report = json.loads((out / "soak.json").read_text())
    assert report["problems"] == [] and report["alerts"] == []
    kinds = {f["kind"] for f in report["faults"]}
    assert {"gap", "nan", "stuck", "clip", "crash", "duplicate", "out_of_order", "clock_jump"} <= kinds
    assert len(report["restarts"]) == sum(f["kind"] == "crash" for f in report["faults"]) == 2
    assert report["windows_not_used"]  # the faults did spoil windows, and none of them alarmed


def test_a_killed_locator_comes_back_with_its_baseline(tmp_path):
    """SIGKILL the locator once it has learnt its baseline and decided pass 3: the launcher restarts
    it, the new life loads the baseline its first life saved (it does not re-learn from passes that
    could already be scoured), and the pier scour of pass 11 is still located."""
    import os
    import signal

    logs = tmp_path / "logs"

    def kill_locator() -> None:
        pid = subprocess.run(["pgrep", "-f", f"scour-locator.*{logs}"], capture_output=True, text=True)
        for p in pid.stdout.split():
            os.kill(int(p), signal.SIGKILL)

    when_logged(logs / "scour_locator.log", "pass 3: no scour", kill_locator)
    r, alerts = run(tmp_path, "graph_restart.yaml", "--params", str(DATA / "params_faults.yaml"))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "scour_locator exited with status -9; restart 1/3" in r.stderr
    log = (logs / "scour_locator.log").read_text()
    assert "baseline learnt and saved to" in log and "baseline loaded from" in log
    assert "learning baseline" not in log.split("baseline loaded from")[1]
    assert [(a["pass"], a["location"]) for a in alerts] == [(11, "pier")], alerts
    # A pass whose data went only to the dead life is reported as lost, not waited for: only passes
    # in flight when the locator died (those after pass 3, before the scoured pass 11 that the new
    # life located) can be lost, one after another from pass 4, and every pass is accounted for.
    import re

    done = re.search(r"(\d+)/12 passes processed", r.stdout)
    lost_m = re.search(r"lost to a restart: \[([\d, ]*)\]", r.stdout)
    lost = [int(x) for x in lost_m[1].split(",")] if lost_m and lost_m[1].strip() else []
    assert done is not None and int(done[1]) + len(lost) == 12, r.stdout
    assert lost == list(range(4, 4 + len(lost))) and 11 not in lost, r.stdout


def test_losing_s2_for_the_whole_scenario_still_alarms_on_m1_and_locates(tmp_path):
    """Issue 18: S2 never delivers a block. The locator marks it offline, learns its baseline and
    identifies M1 from S1, S3 and S4, raises nothing on the healthy passes and locates 1 m of scour
    at the LHS abutment, the pier and the RHS abutment (passes 4, 6, 8) — alarms on M1 alone."""
    r, alerts = run(tmp_path, "graph_no_s2.yaml", "--params", str(DATA / "params_no_s2.yaml"))
    assert r.returncode == 0, r.stdout + r.stderr
    assert [(a["pass"], a["supports"]) for a in alerts] == [(4, ["lhs"]), (6, ["pier"]), (8, ["rhs"])], alerts
    for a in alerts:
        assert "S2" not in a["sensors_used"]
        assert a["shifts_percent"]["M1"] < -0.3  # M1 itself moved: the alarm is on M1
        (support,) = a["supports"]
        assert a["depths_m"][support] == pytest.approx(1.0, abs=0.5)
    log = (tmp_path / "logs" / "scour_locator.log").read_text()
    assert "S2 offline" in log


def test_a_late_locator_holds_the_simulator_back_instead_of_making_it_give_up(tmp_path):
    """The locator comes up 12 s late, longer than the sim would wait for its readers (8 s). Before
    the managed start the sim gave up (EXIT_GRAPH_INCOMPLETE) and was started again; now the
    launcher activates the sim only once the locator and the sensors are active, so it never has
    to give up: no restart, every pass processed, the pier located."""
    import re

    params = tmp_path / "params.yaml"
    params.write_text(
        "scour_locator:\n  ros__parameters:\n    window_s: 6.0\n"
        "scour_sim:\n  ros__parameters:\n    wait_for_subscribers_s: 8.0\n"
    )
    late = "scour_locator=sh -c 'sleep 12; exec \"$@\"' late-locator"
    r, alerts = run(tmp_path, "graph_short.yaml", "--params", str(params), "--wrap", late,
                    "--max-restarts", "3", timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    assert "restart" not in r.stderr, r.stderr
    assert "3/3 passes processed" in r.stdout
    assert [(a["pass"], a["location"]) for a in alerts] == [(2, "pier")]

    def activated(node: str) -> float:
        text = (tmp_path / "logs" / f"{node}.log").read_text()
        return float(re.search(r"\[INFO\] \[(\d+\.\d+)\] \[\w+\]: active", text)[1])

    assert activated("scour_locator") < activated("scour_sim")


def test_a_simulator_whose_readers_never_appear_exits_incomplete_and_is_started_again(tmp_path):
    """Where a reader still never matches (a sim started by hand, or a TLS link that never
    completes): the sim gives up after wait_for_subscribers_s having published nothing, exits
    EXIT_GRAPH_INCOMPLETE, and the launcher's supervisor starts it again (a new life that starts
    itself) rather than failing the run."""
    from msgs_schema.contract import EXIT_GRAPH_INCOMPLETE
    from scourwatch.graph.nodes import SELF_STARTING, NodeProcess
    from scourwatch.graph.supervisor import Supervisor

    e = {**env(), "ROS_DOMAIN_ID": domain()}
    sim = subprocess.run(
        [sys.executable, "-m", "scour_sim_node.node", "--ros-args", "-p",
         f"scenario_file:={DATA / 'graph_short.yaml'}", "-p", "subscribers_per_raw_topic:=1",
         "-p", "wait_for_subscribers_s:=3.0", "-p", f"stats_file:={tmp_path / 'sim.json'}"],
        capture_output=True, text=True, timeout=120, env=e,
    )  # fmt: skip
    assert sim.returncode == EXIT_GRAPH_INCOMPLETE, sim.stdout + sim.stderr
    assert "graph incomplete: too few subscribers" in sim.stderr
    published = json.loads((tmp_path / "sim.json").read_text())["published"]
    assert not any(n for t, n in published.items() if t.startswith("/bridge/raw/")), published
    code = f"import sys; sys.exit({EXIT_GRAPH_INCOMPLETE} if '-p' not in sys.argv else 0)"
    node = NodeProcess(
        "scour_sim", [sys.executable, "-c", code], tmp_path / "sim.log", restart_args=SELF_STARTING
    )
    supervisor = Supervisor([node], e, max_restarts=3, backoff_s=0.05)
    supervisor.start(lambda n: None)
    deadline = time.monotonic() + 20
    events: list[str] = []
    while time.monotonic() < deadline and not (node.restarts and node.returncode == 0):
        events += supervisor.poll()
        time.sleep(0.05)
    assert f"scour_sim exited with status {EXIT_GRAPH_INCOMPLETE}; restart 1/3 in 0.05 s" in events, events
    assert node.returncode == 0 and not supervisor.failed  # its second life (autostart:=true) ran


def test_a_sensor_whose_readers_never_match_gives_up_having_published_nothing(tmp_path):
    """A sensor of a launcher's run (``give_up_unmatched``, set by ``scourwatch run``) whose
    readers have not matched ``wait_for_subscribers_s`` after its activation — here no locator or
    recorder exists; in a run, a DDS link that never completed — exits 75 with one line, having
    published nothing, for the supervisor to start it again (new links; ``--secure``: a new port).
    Without the parameter (a sensor started by hand) it keeps waiting, as before."""
    from msgs_schema.contract import EXIT_GRAPH_INCOMPLETE

    e = {**env(), "ROS_DOMAIN_ID": domain()}
    cmd = [sys.executable, "-m", "sensor_nodes.node", "--ros-args", "-p", "sensor_id:=S1",
           "-p", "subscribers:=2", "-p", "wait_for_subscribers_s:=2.0",
           "-p", f"stats_file:={tmp_path / 's1.json'}"]  # fmt: skip
    t0 = time.monotonic()
    r = subprocess.run(
        [*cmd, "-p", "give_up_unmatched:=true"], capture_output=True, text=True, timeout=120, env=e
    )
    assert r.returncode == EXIT_GRAPH_INCOMPLETE, r.stdout + r.stderr
    line = "scour_sensor_S1: graph incomplete: subscribers of /bridge/sensor/S1 not all matched"
    assert any(s.startswith(line) for s in r.stderr.splitlines()), r.stderr
    assert time.monotonic() - t0 < 60
    published = json.loads((tmp_path / "s1.json").read_text())["published"]
    assert not any(n for t, n in published.items() if t.startswith("/bridge/sensor/")), published
    by_hand = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=e)
    try:
        time.sleep(8.0)  # four times its wait
        assert by_hand.poll() is None, by_hand.communicate()[0]
    finally:
        by_hand.terminate()
        by_hand.wait(timeout=30)
