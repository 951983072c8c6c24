"""rosbag2 MCAP bags: two independent readers, nothing lost, replay reproduces alerts, crash safety,
clear errors for damaged bags, and `bag info` on the committed sample."""

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from msgs_schema import contract
from tests.support.bags import rosbags_messages
from tests.support.domains import fresh_domain

pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed for bag tests")
pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")

from rosbags.rosbag2 import Reader

from scour_sim_node.config import SimulationConfig
from scour_sim_node.vbi import Pass
from scourwatch.bag import rosbag2
from scourwatch.graph.scenario import Scenario
from tests.support.paths import DATA, ROOT

SAMPLE = ROOT / "bags" / "sample"
SCOURWATCH = [sys.executable, "-m", "scourwatch"]


def domain() -> str:
    return fresh_domain()


def env() -> dict[str, str]:
    return {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}


DEMO_SCENARIO = ROOT / "scenarios" / "default.yaml"
DEMO_PARAMS = ROOT / "config" / "params.yaml"


def run(
    tmp: Path, *extra: str, name: str = "run", scenario: Path = DEMO_SCENARIO, params: Path = DEMO_PARAMS
) -> tuple[subprocess.CompletedProcess, list]:
    alerts = tmp / f"{name}_alerts.json"
    cmd = [*SCOURWATCH, "run", "--scenario", str(scenario), "--params",
           str(params), "--alerts-json", str(alerts), "--domain-id", domain(),
           "--log-dir", str(tmp / f"{name}_logs"),
           "--stats-dir", str(tmp / f"{name}_stats"), *extra]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env())
    assert r.returncode == 0, r.stdout + r.stderr
    return r, json.loads(alerts.read_text())


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("recorded")
    bag = tmp / "demo"
    _, alerts = run(tmp, "--bag", str(bag))
    stats = [json.loads(p.read_text()) for p in (tmp / "run_stats").glob("*.json")]
    return tmp, bag, alerts, stats


def empty_in_a_pass_run() -> set[str]:
    """The recorder opens every contract topic; in a pass scenario without an axle detector or a
    site only the axle detector's, the thermometers', a traffic stream's (episodes, vehicles) and,
    without --secure, the host identities stay empty."""
    empty = {contract.AXLE_CROSSINGS.name, contract.departure(contract.AXLE_DETECTOR).name}
    empty.add(contract.IDENTITY.name)
    empty |= {contract.temperature(t).name for t in contract.THERMOMETERS}
    return empty | {contract.episodes(s).name for s in contract.SENSORS} | {contract.VEHICLE_TRUTH.name}


def mcap_ros2_messages(bag: Path) -> list[tuple[str, object]]:
    from mcap_ros2.reader import read_ros2_messages

    out = []
    for f in sorted(bag.glob("*.mcap")):
        out += [(m.channel.topic, m.ros_msg) for m in read_ros2_messages(str(f))]
    return out


def test_two_independent_readers_decode_every_message_to_the_published_values(recorded):
    _, bag, _, _ = recorded
    a, b = rosbags_messages(bag), mcap_ros2_messages(bag)
    assert len(a) == len(b) == rosbag2.info(bag).message_count > 1000
    blocks_a = {(t, m.pass_id, m.first_index): np.asarray(m.accel) for t, m in a if hasattr(m, "accel")}
    blocks_b = {(t, m.pass_id, m.first_index): np.asarray(m.accel) for t, m in b if hasattr(m, "accel")}
    assert blocks_a.keys() == blocks_b.keys()
    for k in blocks_a:
        assert np.array_equal(blocks_a[k], blocks_b[k])
    # The raw blocks equal an independent run of the same passes through the core.
    scenario = Scenario.from_yaml(DEMO_SCENARIO)
    sim = SimulationConfig(free_vibration_s=scenario.free_vibration_s + 1.0)
    for pid, spec in enumerate(scenario.passes):
        for block in Pass(spec, sim=sim).blocks(250):
            for j, s in enumerate(("S1", "S2", "S3", "S4")):
                assert np.array_equal(blocks_a[(f"/bridge/raw/{s}", pid, block.start)], block.accel[:, j])
    alerts_a = [m for t, m in a if t == "/scour/alerts"]
    alerts_b = [m for t, m in b if t == "/scour/alerts"]
    assert [m.location for m in alerts_a] == [m.location for m in alerts_b] == [2]  # the pier
    assert list(alerts_a[0].shifts_percent) == list(alerts_b[0].shifts_percent)


def test_nothing_lost_published_equals_recorded_for_every_topic(recorded):
    _, bag, _, stats = recorded
    published = Counter()
    for s in stats:
        published.update({k: n for k, n in s["published"].items() if k not in contract.unrecorded_topics()})
    in_bag = {t.name: t.count for t in rosbag2.info(bag).topics}
    optional = empty_in_a_pass_run()
    assert {t for t, n in in_bag.items() if n == 0} == optional
    in_bag = {t: n for t, n in in_bag.items() if t not in optional}
    assert set(published) == set(in_bag), set(published) ^ set(in_bag)
    for topic, n in published.items():
        assert in_bag[topic] == n, (topic, n, in_bag[topic])


@pytest.mark.parametrize("rate", ["1", "10"])
def test_replay_of_the_raw_topics_reproduces_the_alerts(recorded, rate, tmp_path):
    _, bag, live, _ = recorded
    _, replayed = run(tmp_path, "--replay", str(bag), "--rate", rate, "--timeout", "90", name=f"replay{rate}")
    assert [(a["pass"], a["location"], a["supports"]) for a in replayed] == [
        (a["pass"], a["location"], a["supports"]) for a in live
    ]
    for x, y in zip(replayed, live, strict=True):
        for mode, v in y["shifts_percent"].items():
            assert x["shifts_percent"][mode] == pytest.approx(v, rel=1e-9, abs=1e-12)


CHILD = textwrap.dedent(
    """
    import sys, numpy as np
    from scourwatch.bag.rosbag2 import BagWriter, qos_dict
    w = BagWriter(sys.argv[1], chunk_size=64 * 1024)
    qos = [qos_dict("reliable", "volatile", 10)]
    w.add_topic("/x", "std_msgs/msg/Float64MultiArray", "float64[] data", qos)
    payload = np.arange(500, dtype=np.float64).tobytes()
    n_write = int(sys.argv[2])
    for n in range(n_write):
        w.write("/x", payload, 10**9 + n, 10**9 + n)
    print(n_write, flush=True)
    sys.stdin.read()  # mid-recording (the chunk being filled is not flushed) until killed
    """
)


def test_kill_9_mid_recording_loses_at_most_the_last_chunk(tmp_path):
    bag = tmp_path / "crashed"
    # The writer stops after exactly 2000 messages and waits, mid-chunk, to be killed (it once ran on
    # while the test read its progress lines, and wrote more than the test knew of).
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(bag), "2000"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    written = int(child.stdout.readline())
    child.send_signal(signal.SIGKILL)
    child.wait()
    per_chunk = 64 * 1024 // 4000 + 1
    r = subprocess.run([*SCOURWATCH, "bag", "check", str(bag)], capture_output=True, text=True)
    assert r.returncode == 1 and "metadata.yaml is missing" in r.stdout + r.stderr
    readable = int(r.stdout.split(" messages readable")[0].split()[-1])
    r = subprocess.run([*SCOURWATCH, "bag", "recover", str(bag)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "crashed_recovered"
    assert rosbag2.check(out).ok
    kept = rosbag2.info(out).message_count
    assert kept == readable
    # Everything written before the kill survives, but for the chunk being filled.
    assert written - 2 * per_chunk <= kept <= written, (written, kept, per_chunk)
    assert len(rosbags_messages_raw(out)) == kept


def test_kill_9_of_the_recorder_mid_scenario_then_check_and_recover(tmp_path):
    bag = tmp_path / "killed"
    cmd = [*SCOURWATCH, "run", "--scenario", str(DEMO_SCENARIO), "--params", str(DEMO_PARAMS),
           "--bag", str(bag),
           "--domain-id", domain(), "--log-dir", str(tmp_path / "logs")]  # fmt: skip
    run_proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env())
    mcap = bag / "killed_0.mcap"
    t0 = time.monotonic()
    while not (mcap.exists() and mcap.stat().st_size > 600_000):
        assert time.monotonic() - t0 < 120 and run_proc.poll() is None, run_proc.communicate()
        time.sleep(0.05)
    pid = subprocess.run(["pgrep", "-f", f"bag:={bag}"], capture_output=True, text=True).stdout.split()[0]
    os.kill(int(pid), signal.SIGKILL)
    _, err = run_proc.communicate(timeout=120)
    assert run_proc.returncode == 1 and "scour_record" in err  # the dead recorder is named
    r = subprocess.run([*SCOURWATCH, "bag", "check", str(bag)], capture_output=True, text=True)
    assert r.returncode == 1 and "metadata.yaml is missing" in r.stdout
    readable = int(r.stdout.split(" messages readable")[0].split()[-1])
    assert readable > 500
    r = subprocess.run([*SCOURWATCH, "bag", "recover", str(bag)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    recovered = tmp_path / "killed_recovered"
    assert rosbag2.check(recovered).ok and rosbag2.info(recovered).message_count == readable
    assert len(rosbags_messages_raw(recovered)) == readable


def rosbags_messages_raw(bag: Path) -> list:
    with Reader(bag) as reader:
        return list(reader.messages())


def one_line_error(args: list[str]) -> str:
    r = subprocess.run([*SCOURWATCH, *args], capture_output=True, text=True)
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    return lines[0]


@pytest.fixture()
def sample_copy(tmp_path):
    dst = tmp_path / "sample"
    shutil.copytree(SAMPLE, dst)
    return dst


def test_damaged_bags_give_one_line_errors(sample_copy, tmp_path):
    mcap = next(sample_copy.glob("*.mcap"))
    data = mcap.read_bytes()
    # Truncated file.
    mcap.write_bytes(data[: len(data) // 2])
    msg = one_line_error(["bag", "check", str(sample_copy)])
    assert "bag check" in msg and ("byte" in msg or "footer" in msg)
    assert "no MCAP summary" in one_line_error(
        ["bag", "info", str(sample_copy)]
    ) or "unreadable" in one_line_error(["bag", "info", str(sample_copy)])
    # One flipped byte inside a chunk.
    flipped = bytearray(data)
    flipped[len(data) // 3] ^= 0xFF
    mcap.write_bytes(bytes(flipped))
    msg = one_line_error(["bag", "check", str(sample_copy)])
    assert "corrupt" in msg or "unreadable" in msg or "crc" in msg.lower()
    # Missing metadata.yaml.
    mcap.write_bytes(data)
    (sample_copy / "metadata.yaml").unlink()
    assert "metadata.yaml is missing" in one_line_error(["bag", "info", str(sample_copy)])
    # A directory that is not a bag, and a path that does not exist.
    (tmp_path / "notabag").mkdir()
    (tmp_path / "notabag" / "x.txt").write_text("hello")
    assert "not a bag" in one_line_error(["bag", "info", str(tmp_path / "notabag")])
    assert "no such bag" in one_line_error(["bag", "check", str(tmp_path / "nothing")])
    assert "not a bag folder" in one_line_error(["bag", "info", str(mcap)])


def test_bag_info_on_the_committed_sample_matches_rosbags():
    bi = rosbag2.info(SAMPLE)
    assert 0 < sum(f.stat().st_size for f in bi.files) <= 5 * 2**20
    with Reader(SAMPLE) as reader:
        counts = Counter(c.topic for c, _, _ in reader.messages())
        assert reader.message_count == bi.message_count
    assert {t.name for t in bi.topics if not t.count} == empty_in_a_pass_run()
    assert {t.name: t.count for t in bi.topics if t.count} == dict(counts)
    r = subprocess.run([*SCOURWATCH, "bag", "info", str(SAMPLE)], capture_output=True, text=True)
    assert r.returncode == 0
    for topic, n in counts.items():
        assert f"Topic: {topic}" in r.stdout and f"Count: {n} " in r.stdout
    assert rosbag2.check(SAMPLE).ok


def test_export_csv_and_plot(tmp_path):
    r = subprocess.run([*SCOURWATCH, "bag", "export", str(SAMPLE), "--topic", "/bridge/sensor/S2",
                        "--csv", str(tmp_path / "s2.csv")], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    rows = (tmp_path / "s2.csv").read_text().splitlines()
    assert rows[0].startswith("pass_id,sample_index,time_s,accel_m_s2")
    samples = sum(len(m.accel) for t, m in mcap_ros2_messages(SAMPLE) if t == "/bridge/sensor/S2")
    assert len(rows) - 1 == samples > 10_000
    assert "no topic '/nope'" in one_line_error(
        ["bag", "export", str(SAMPLE), "--topic", "/nope", "--csv", "x"]
    )
    r = subprocess.run(
        [*SCOURWATCH, "plot", str(SAMPLE), "--out", str(tmp_path / "plots")], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    for name in ("window_spectra.png", "frequency_shifts.png"):
        assert (tmp_path / "plots" / name).stat().st_size > 10_000


def test_recording_to_an_existing_bag_is_refused(tmp_path):
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "f").write_text("x")
    msg = one_line_error(["run", "--scenario", str(DATA / "graph_short.yaml"), "--bag", str(tmp_path / "b")])
    assert "exists and is not empty" in msg
