"""What every node process shares: safe environment defaults, a clean spin, message helpers."""

from __future__ import annotations

import faulthandler
import os
import re
import signal
import subprocess
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from bridge_model.errors import UserError
from msgs_schema.contract import EXIT_GRAPH_INCOMPLETE, Qos

LOCALHOST_PROFILE = Path(__file__).with_name("fastdds_localhost.xml")
"""Fast DDS profile: shared memory + UDP on 127.0.0.1 only."""


SPIN_SLICE_S = 0.2  # an executor turn's longest wait: how late a signal may be handled
EXIT_DUMP_S = 9.0
"""A node whose exit path (acknowledgements, teardown) takes longer than this writes every
thread's stack into its log: the launcher escalates to SIGTERM at 12 s, and a hang there must
leave evidence of where it was (``faulthandler``; SIGUSR1 does the same at any time)."""

TEARDOWN_S = 4.0
"""Once a node's own goodbye is done (``goodbye``: its last messages acknowledged), the
middleware's teardown gets this long. rclpy's ``destroy_node`` was seen to hang for ever in
``destroy_when_not_in_use`` (the DDS participant's deletion; 2 starts in ~150, the sim's and a
sensor's), holding the GIL, so no Python thread can act then: past this faulthandler's C watchdog
writes every thread's stack into the log and a watchdog process ends the node, saying the exit
code the node meant (``TEARDOWN_LEFT``, read back by ``teardown_code``), instead of the launcher
killing it with nothing said."""

TEARDOWN_LEFT = "exit: the middleware's teardown did not return in"
"""The start of the line the teardown watchdog writes before it ends a hung node."""

_WATCHDOG = """
import os, signal, sys, time
pid, limit, code, left = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
deadline = time.monotonic() + limit
while time.monotonic() < deadline:
    time.sleep(0.05)
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        sys.exit(0)
print(f"{left} {limit:g} s; leaving without it (exit code {code}; stacks above)", file=sys.stderr, flush=True)
os.kill(pid, signal.SIGKILL)
"""

BLAS_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""One BLAS thread per node process: each node is one pipeline, seven of them share the machine's
cores, and OpenBLAS's spinning worker threads in several processes at once stalled the sim and the
locator for seconds (as the study measured: 8 s a pass instead of 0.5 s on 2 cores)."""


def localhost_defaults(env: dict[str, str] | None = None, domain_id: int | None = None) -> dict[str, str]:
    """DDS stays on this host unless the user explicitly set otherwise (DEVELOPERS.md network rule).

    Range LOCALHOST (or unset) is implemented by the Fast DDS profile ``LOCALHOST_PROFILE``, with
    the rmw's own range left at SYSTEM_DEFAULT: the rmw's LOCALHOST mode still opens two UDP
    sockets on 0.0.0.0 and the host's address (seen with ``ss``), the profile binds every socket
    to 127.0.0.1 and joins discovery multicast on lo alone. A user's own profile file or range
    (SUBNET for several hosts, say) is left as it is.
    """
    env = dict(os.environ if env is None else env)
    own_profile = env.get("FASTRTPS_DEFAULT_PROFILES_FILE") or env.get("FASTDDS_DEFAULT_PROFILES_FILE")
    if env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST") in ("", "LOCALHOST") and not own_profile:
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(LOCALHOST_PROFILE)
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
        env.pop("ROS_LOCALHOST_ONLY", None)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    for var in BLAS_THREAD_VARS:
        env.setdefault(var, "1")
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    env.setdefault("ROS_DOMAIN_ID", "42")
    return env


def stamp_to_seconds(stamp: Any) -> float:
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def seconds_to_stamp(t: float) -> Any:
    from builtin_interfaces.msg import Time

    sec = int(np.floor(t))
    return Time(sec=sec, nanosec=min(round((t - sec) * 1e9), 999_999_999))


class _Interrupts:
    """Where SIGINT/SIGTERM may land. Inside ``publishing()`` it waits: a signal arriving during
    the C call of a publish was handled the moment it returned, before the publish was counted,
    so the bag held one message more than the node said it had published (CI soak, 1 run in 3).
    rclpy's executor is held the same way: an interrupt raised inside it, between the first
    lines of a ``Task``'s constructor, left a half-built task whose ``__del__`` printed a
    traceback into the node's log at shutdown (CI, the faults graph test)."""

    held = 0
    pending = False


def _interrupt(signum: int, frame: Any) -> None:
    if _Interrupts.held:
        _Interrupts.pending = True
        return
    raise KeyboardInterrupt


def _unraisable(hook: Any) -> None:
    """An interrupt raised where Python cannot pass it on (a C callback: numba's JIT notifying its
    cache as the sim's kernel loaded at the first pass) is printed and dropped by Python, and the
    node ran on to the end of its scenario (CI: SIGINT 8 s into a run, the launcher waited 13.9 s).
    It is kept pending instead, for the next publish or executor turn (≤ SPIN_SLICE_S) to raise."""
    if hook.exc_type is KeyboardInterrupt:
        _Interrupts.pending = True
        return
    sys.__unraisablehook__(hook)


class publishing:
    """A publish and its count as one step: an interrupt waits until both are done."""

    def __enter__(self) -> None:
        _Interrupts.held += 1

    def __exit__(self, *exc: object) -> None:
        _Interrupts.held -= 1
        # An exception already on its way out keeps the interrupt pending: a caller that catches
        # it must not swallow the signal too (the next step out of ``publishing()`` raises it).
        if not _Interrupts.held and _Interrupts.pending and exc[0] is None:
            _Interrupts.pending = False
            raise KeyboardInterrupt


class GraphIncomplete(TimeoutError):
    """A producer's readers did not all appear in time; nothing was published."""


def spin_node(
    make_node: Callable[[], Any],
    args: Sequence[str] | None = None,
    spin: bool = True,
    kind: str | None = None,
) -> int:
    """Init rclpy, build the node, spin until SIGINT or shutdown, tear down without a traceback.

    ``args``: the full argv (program first; default sys.argv). With ``kind`` (a node of the
    parameter table) the command line is checked first: ``--help`` prints the node's parameters
    and exits 0, a bad parameter or params file is one line and exit 2 (``node_args``)."""
    argv = list(sys.argv if args is None else args)
    if kind is not None:
        from msgs_schema.params import ParamError
        from scour_ros.node_args import PROGRAMS, ArgsError, check, help_text

        try:
            parsed, rest = check(kind, argv[1:])
        except (ArgsError, ParamError) as exc:
            print(f"{PROGRAMS[kind]}: error: {exc}", file=sys.stderr)
            return 2
        if parsed.help:
            print(help_text(kind))
            return 0
        argv = [argv[0] if argv else PROGRAMS[kind], *rest]
    os.environ.update(localhost_defaults())
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)  # also for a node started by hand (BLAS_THREAD_VARS)
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    # Our own SIGINT/SIGTERM handling: rclpy's would shut the context down at once, and a node
    # could then no longer wait for its last messages (the final diagnostics) to be acknowledged.
    # Python's KeyboardInterrupt lands between executor turns (``_spin``: at most SPIN_SLICE_S).
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
    sys.unraisablehook = _unraisable
    faulthandler.register(signal.SIGUSR1, all_threads=True)  # the launcher's "where are you?"
    node = None
    code = 0
    try:
        node = make_node()
        if getattr(node, "autostart", True) and hasattr(node, "bring_up"):
            node.bring_up()  # configure and activate now (else the launcher or a person does)
        if spin:
            _spin(rclpy, node)
        else:
            node.wait_while_inactive()
            code = 0 if node.finished else int(node.run() or 0)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # a node that dies says why, in one line, and exits non-zero
        name = getattr(node, "get_name", lambda: kind or "node")()
        if isinstance(exc, GraphIncomplete):  # nothing published yet: the launcher may start it again
            print(f"{name}: graph incomplete: {exc}", file=sys.stderr)
            code = EXIT_GRAPH_INCOMPLETE
        elif isinstance(exc, UserError):  # a bad scenario, parameter or file: the user's to fix
            print(f"{name}: error: {exc}", file=sys.stderr)
            code = 2
        else:
            print(f"{name}: fatal: {type(exc).__name__}: {exc}", file=sys.stderr)
            code = 1
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second signal must not cut the goodbye short
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        _Interrupts.pending = False  # the node is ending: nothing left to interrupt
        faulthandler.dump_traceback_later(EXIT_DUMP_S)
        if node is not None:
            try:
                node.goodbye()
            except Exception:
                pass
        bounded_teardown(lambda: _teardown(rclpy, node), code)
        faulthandler.cancel_dump_traceback_later()
    leave(code)


def leave(code: int) -> NoReturn:
    """End the node's process now that its work and teardown are done, without the interpreter's
    finalization: a middleware object collected there hung a sensor's exit for ever (``--secure``
    start-up runs: "Garbage-collecting", no Python frame, after its teardown had returned), and
    the launcher counted a node that had done all its work as failed."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def _teardown(rclpy: Any, node: Any) -> None:
    if node is not None:
        node.destroy_node()
    rclpy.try_shutdown()


def bounded_teardown(teardown: Callable[[], None], code: int, limit_s: float = TEARDOWN_S) -> None:
    """Run ``teardown``; if it has not returned within ``limit_s``, every thread's stack goes to
    stderr (faulthandler's C thread needs no GIL) and a watchdog process ends this one, writing the
    ``TEARDOWN_LEFT`` line with ``code`` first (``teardown_code`` reads it back from the log)."""
    faulthandler.dump_traceback_later(limit_s)
    argv = [str(os.getpid()), f"{limit_s + 0.3:g}", str(code), TEARDOWN_LEFT]
    watchdog = subprocess.Popen(
        [sys.executable, "-I", "-S", "-c", _WATCHDOG, *argv],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
    )
    try:
        teardown()
    finally:
        watchdog.kill()
        watchdog.wait()
        faulthandler.cancel_dump_traceback_later()


def teardown_code(returncode: int | None, log_tail: str) -> int | None:
    """A node's exit status as the node meant it: killed by its own teardown watchdog (SIGKILL after
    the ``TEARDOWN_LEFT`` line), the code that line names; otherwise the status itself."""
    if returncode != -signal.SIGKILL:
        return returncode
    found = re.findall(re.escape(TEARDOWN_LEFT) + r".*\(exit code (-?\d+);", log_tail)
    return int(found[-1]) if found else returncode


def diagnostic_array(node: Any, level: int, message: str, values: dict[str, Any]) -> Any:
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    arr = DiagnosticArray()
    arr.header.stamp = node.get_clock().now().to_msg()
    status = DiagnosticStatus(
        level=bytes([level]), name=node.get_name(), message=message, hardware_id="scourwatch"
    )
    status.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
    arr.status = [status]
    return arr


def qos_profile(qos: Qos) -> Any:
    """The contract's QoS as rclpy's profile (keep-last of its depth)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=qos.depth,
        reliability=ReliabilityPolicy.RELIABLE
        if qos.reliability == "reliable"
        else ReliabilityPolicy.BEST_EFFORT,
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL
            if qos.durability == "transient_local"
            else DurabilityPolicy.VOLATILE
        ),
    )


def _spin(rclpy: Any, node: Any) -> None:
    """``rclpy.spin`` whose signals land between executor turns, never inside one."""
    executor = rclpy.get_global_executor()
    executor.add_node(node)
    try:
        while executor.context.ok() and not getattr(node, "finished", False):
            with publishing():
                executor.spin_once(timeout_sec=SPIN_SLICE_S)
            if getattr(node, "fatal", None) is not None:  # a transition failed: end with its cause
                raise node.fatal
    finally:
        executor.remove_node(node)


def rclpy_spin_once(node: Any, timeout_s: float) -> None:
    """Handle what has arrived for a node that is not spinning (a producer's ``run`` loop); a
    signal waits until the executor's turn is over."""
    import rclpy

    with publishing():
        rclpy.spin_once(node, timeout_sec=timeout_s)
