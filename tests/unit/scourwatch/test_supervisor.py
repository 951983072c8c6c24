"""The launcher's stop path: a node that will not go leaves its stacks in its log."""

from __future__ import annotations

import subprocess
import sys
import time

from scourwatch.graph.nodes import NodeProcess
from scourwatch.graph.supervisor import stop_nodes

# A process that ignores SIGINT and SIGTERM (as a node hung in its exit path does, having set
# both to SIG_IGN) and answers SIGUSR1 with its stacks, as spin_node registers it.
HUNG = """
import faulthandler, signal, sys, time
signal.signal(signal.SIGINT, signal.SIG_IGN)
signal.signal(signal.SIGTERM, signal.SIG_IGN)
faulthandler.register(signal.SIGUSR1, all_threads=True)
def stuck_in_teardown():
    while True:
        time.sleep(0.05)
print("ready", flush=True)
stuck_in_teardown()
"""


def test_a_node_that_will_not_stop_writes_where_it_hangs_before_it_is_killed(tmp_path):
    log_path = tmp_path / "hung.log"
    node = NodeProcess(name="scour_sensor_S9", cmd=[sys.executable, "-c", HUNG], log_path=log_path)
    node.log = open(log_path, "wb")
    node.proc = subprocess.Popen(node.cmd, stdout=node.log, stderr=subprocess.STDOUT, start_new_session=True)
    deadline = time.monotonic() + 20
    while "ready" not in log_path.read_text() and time.monotonic() < deadline:
        time.sleep(0.05)
    stop_nodes([node], grace_s=0.5)
    node.log.close()
    text = log_path.read_text()
    assert node.proc.returncode == -9, node.stopped
    assert "SIGKILL after" in node.stopped
    assert "stuck_in_teardown" in text, text  # the stack names the function it hung in
