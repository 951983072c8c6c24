"""Start-up without races: the whole graph started on a short scenario 30 times plainly and 20
times with ``--secure`` on one host (make test-startup, run by .ci/run); every start processes
every pass, and every sensor's output reaches the bag as whole as its input came (nothing lost
while discovery settles).

No retry: a start that fails is a failure. Causes found and fixed: under ``--secure`` a TCP peer
listed without its discovery port was tried at participant ids 0–3 only (``tls_profile``), so a
participant that drew a higher id was never found (the sim waited 60 s for S1 in 1 of 12 starts);
and a sensor whose last block arrived while its readers were still unmatched held it for ever
(``sensor_nodes.node._release_held``, now also on a timer). Under ``--secure`` a pair of
participants sometimes never matches over Fast DDS 2.14.5's TCP transport (about 1 start in 10 on
2 cores: the launcher and a sensor, a sensor and the recorder, the sim and a sensor's reader), and
a new process on the same port met the same broken link (a sensor three lives in a row, the sim
twice): so the graph mends it by a new participant on a port no one used (the launcher renews a
node it cannot see; a sensor whose readers never match gives up and is restarted;
``placement.renew_profile``).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tests.support.domains import fresh_domain
from tests.support.paths import ROOT

pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed for graph tests")
pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")

pytestmark = pytest.mark.startup

SCENARIO = ROOT / "tests" / "data" / "graph_startup.yaml"
PARAMS = ROOT / "tests" / "data" / "params_short.yaml"
PLAIN_STARTS, SECURE_STARTS = 30, 20
SENSORS = ("S1", "S2", "S3", "S4")


@pytest.fixture(scope="module")
def keydir(tmp_path_factory) -> Path:
    """The network's CA and one host, ``hub``, that every node runs as (the README's commands)."""
    net = tmp_path_factory.mktemp("net")
    for cmd in (["init", str(net)], ["issue", str(net), "hub"]):
        subprocess.run([sys.executable, "-m", "scourwatch", "keys", *cmd], check=True, capture_output=True)
    return net


def bag_counts(bag: Path) -> dict[str, int]:
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}


def start_once(tmp_path: Path, *extra: str) -> None:
    logs, bag = tmp_path / "logs", tmp_path / "bag"
    env = {**os.environ, "ROS_DOMAIN_ID": fresh_domain(), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    cmd = [sys.executable, "-m", "scourwatch", "run", "--scenario", str(SCENARIO), "--params", str(PARAMS),
           "--log-dir", str(logs), "--bag", str(bag), *extra]  # fmt: skip
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=240, cwd=ROOT)
    tails = "\n".join(f"--- {f.name}\n{f.read_text()[-1500:]}" for f in sorted(logs.glob("*.log")))
    assert p.returncode == 0, f"{p.stdout}\n{p.stderr}\n{tails}"
    assert "2/2 passes processed" in p.stdout, f"{p.stdout}\n{tails}"
    assert "without every subscriber" not in tails and "starting without" not in tails, tails
    counts = bag_counts(bag)
    for s in SENSORS:
        raw, out = counts[f"/bridge/raw/{s}"], counts[f"/bridge/sensor/{s}"]
        assert raw > 0 and out == raw, f"{s}: {raw} raw blocks, {out} sensor blocks in the bag\n{tails}"
        assert counts[f"/bridge/sensor/{s}/departure"] == 2, (s, counts)


@pytest.mark.parametrize("start", range(PLAIN_STARTS))
def test_a_plain_start_processes_every_pass_and_loses_nothing(tmp_path, start):
    start_once(tmp_path)


@pytest.mark.startup_secure
@pytest.mark.parametrize("start", range(SECURE_STARTS))
def test_a_secure_start_processes_every_pass_and_loses_nothing(tmp_path, keydir, start):
    start_once(tmp_path, "--secure", str(keydir))
