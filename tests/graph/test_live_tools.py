"""The tools a user looks at a running graph with: ``scourwatch topics`` and ``echo``."""

import subprocess
import threading

import pytest

from tests.support.graph import DATA, SCOURWATCH, domain, env, when_logged

pytest.importorskip("rclpy", reason="ROS 2 (make install) is needed for graph tests")
pytest.importorskip("scour_msgs", reason="scour_msgs is built by make install")


def test_topics_lists_every_sensor_and_counts_no_history_and_echo_reads_an_alert(tmp_path):
    d = domain()
    logs = tmp_path / "logs"
    # The short scenario's 6 s window, in real time: the graph is still up after discovery and 3 s.
    params = tmp_path / "params.yaml"
    params.write_text(
        "scour_locator:\n  ros__parameters:\n    window_s: 6.0\n"
        "scour_sim:\n  ros__parameters:\n    realtime_factor: 1.0\n"
    )
    run = subprocess.Popen(
        [*SCOURWATCH, "run", "--scenario", str(DATA / "graph_short.yaml"), "--params", str(params),
         "--domain-id", d, "--log-dir", str(logs)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env(),
    )  # fmt: skip
    listed: dict[str, str] = {}
    started = threading.Event()
    when_logged(logs / "scour_sim.log", "pass 0:", started.set)
    try:
        assert started.wait(240), "the graph never started its first pass"
        cmd = [*SCOURWATCH, "echo", "/scour/alerts", "--count", "1", "--timeout", "240", "--domain-id", d]
        echo = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env())
        topics = subprocess.run([*SCOURWATCH, "topics", "--domain-id", d], capture_output=True, text=True,
                                timeout=120, env=env())  # fmt: skip
        assert topics.returncode == 0, topics.stderr
        for line in topics.stdout.splitlines():
            listed[line.split()[0]] = line
        for s in ("S1", "S2", "S3", "S4"):
            assert f"/bridge/raw/{s}" in listed and f"/bridge/sensor/{s}" in listed, topics.stdout
        # Six nodes publish /diagnostics about once a second (plus one per decision): a rate far
        # above that would be the latched history counted as traffic (it read 74.9 Hz).
        diag = float(listed["/diagnostics"].split()[-2])
        assert 0 < diag < 20, listed["/diagnostics"]
        said, err = echo.communicate(timeout=300)
        assert echo.returncode == 0, err
        assert "# TRUSTED" in said and "location_name: pier" in said, said
        sig = [ln for ln in said.splitlines() if ln.startswith("signature:")]
        assert len(sig) == 1 and len(sig[0].split()[1]) == 128, said  # 64 bytes, one hex line
    finally:
        out, _ = run.communicate(timeout=300)
    assert run.returncode == 0, out
