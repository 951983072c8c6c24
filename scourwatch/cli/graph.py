"""``run`` and ``soak``: the whole node graph on a scenario."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from scourwatch.cli.common import UsageError, domain_of, event_printer
from scourwatch.studies.progress import progress

if TYPE_CHECKING:
    from scourwatch.graph.monitor import RunResult
    from scourwatch.graph.nodes import RunOptions
    from scourwatch.security.placement import Placement


def cmd_run(args: argparse.Namespace) -> int:
    from scourwatch.graph.scenario import Scenario

    scenario = Scenario.from_yaml(args.scenario)  # validated before anything starts
    options = _run_options(args)
    if args.print_commands:
        from scourwatch.graph.nodes import by_hand_script

        print(by_hand_script(options))
        return 0
    return run_and_report(scenario, options, args.alerts_json, args.log_dir)


def _what(scenario: Any) -> str:
    """What a run plays, for its first line."""
    if scenario.imu is not None:
        i = scenario.imu
        return (
            f"Imu drivers on {i.topic} ({i.rate_hz:g} Hz, axis {i.axis}),"
            f" baseline {scenario.baseline_passes} M1 windows"
        )
    if scenario.recording is not None:
        r = scenario.recording
        return (
            f"recording {r.bag.name} ({r.duration_s:.1f} s at {r.rate_hz:g} Hz),"
            f" baseline {scenario.baseline_passes} M1 windows"
        )
    if scenario.world.traffic is not None:
        t = scenario.world.traffic
        return f"traffic stream of {t.duration_s:g} s, baseline {scenario.baseline_passes} M1 windows"
    return f"{len(scenario.passes)} passes, baseline {scenario.baseline_passes}"


def run_and_report(
    scenario: Any, options: RunOptions, alerts_json: str | None, log_dir: str, command: str = "run"
) -> int:
    """Run the graph, print its alerts as they come and a last line; the exit status."""
    from scourwatch.graph.launch import run_graph

    print(
        f"scourwatch {command}: {_what(scenario)}, domain {options.domain_id}, logs in {log_dir}", flush=True
    )
    if options.foxglove is not None:
        print(write_live_layout(scenario, options.foxglove, Path(log_dir)), flush=True)
    try:
        result = run_graph(
            options, on_alert=lambda a: print(a.text(), flush=True), on_event=event_printer(command)
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if options.bag is not None:
        print(f"bag: {options.bag}")
    if alerts_json:
        Path(alerts_json).write_text(json.dumps([a.to_json() for a in result.alerts], indent=1))
    if result.interrupted:
        return run_status(result, log_dir)
    print(_done_line(scenario, result))
    status = run_status(result, log_dir)
    short = _undecided(scenario, result)
    if status == 0 and short:
        print(f"scourwatch {command}: {short}", file=sys.stderr)
        return 1
    return status


def write_live_layout(scenario: Any, at: tuple[str, int], log_dir: Path) -> str:
    """Write the run's bridge's Foxglove layout into the log directory; where to connect."""
    from scourwatch.live.layout import plan_of, write_layout

    try:
        plan = plan_of(scenario.bridge_file)
        path = write_layout(plan, log_dir / "foxglove_layout.json")
    except ValueError as exc:
        raise UsageError(f"--foxglove: {exc}") from None
    except OSError as exc:
        raise UsageError(f"--foxglove: cannot write the layout into {log_dir}: {exc.strerror}") from None
    return f"Foxglove: open ws://{at[0]}:{at[1]} (Foxglove WebSocket), then Import layout {path}"


def _undecided(scenario: Any, result: RunResult) -> str:
    """Real data too short to decide on: no usable window, or fewer than its baseline needs ("": it
    decided)."""
    if scenario.recording is None and scenario.imu is None:
        return ""
    st = result.stream_status
    used = int(st.get("windows_used_M1", "0") or 0)
    learnt = int(st.get("baseline_windows", "0") or 0)
    what = "the recording" if scenario.recording is not None else "the drivers' data"
    if used == 0 and learnt == 0:
        return f"{what} gave no usable free-vibration window: nothing was decided"
    if st.get("baseline") == "learning":
        return (
            f"{what} gave {learnt} usable window(s) and the baseline needs {scenario.baseline_passes}:"
            " nothing was decided (a longer recording, fewer --baseline-windows, or --baseline FILE)"
        )
    return ""


def _done_line(scenario: Any, result: RunResult) -> str:
    restarts = f", {len(result.restarts)} restart(s)" if result.restarts else ""
    if scenario.stream:
        st = result.stream_status
        rates = ", ".join(
            f"{k[len('windows_per_hour_') :]} {v}" for k, v in st.items() if k.startswith("windows_per_hour_")
        )
        traffic, rec = scenario.world.traffic, scenario.recording
        told = result.stream_told_s - (rec.start_s if rec is not None else 0.0)
        if traffic is not None or rec is not None:
            length = traffic.duration_s if traffic is not None else rec.duration_s
            heard = f"stream told to {told:.0f} s of {length:.0f} s"
        else:
            heard = f"drivers heard to stamp {result.stream_told_s:.1f} s"
        return (
            f"done in {result.wall_s:.1f} s: {heard}, {st.get('windows_used_M1', '0')} M1 windows decided, "
            f"usable windows per hour: {rates or 'none'}; {len(result.alerts)} alert(s)" + restarts
        )
    bad = [p for p, w in sorted(result.windows.items()) if not w["ok"]]
    return (
        f"done in {result.wall_s:.1f} s: {len(result.windows)}/{len(scenario.passes)} passes processed, "
        f"{len(result.alerts)} alert(s)"
        + (f", windows not used: {bad}" if bad else "")
        + restarts
        + (f", lost to a restart: {result.lost_passes}" if result.lost_passes else "")
    )


def cmd_locate(args: argparse.Namespace) -> int:
    """``scourwatch locate BAG``: a recording scenario written to the log folder, then run."""
    import yaml

    from msgs_schema.params import validate_params_file
    from scourwatch.graph.nodes import RunOptions
    from scourwatch.graph.scenario import Scenario

    domain_of(args, 42)
    log_dir = Path(args.log_dir)
    doc: dict[str, Any] = {"recording": str(Path(args.recording).resolve())}
    if args.bridge:
        doc["bridge"] = str(Path(args.bridge).resolve())
    doc["baseline_windows"] = args.baseline_windows
    scenario = Scenario.from_dict(doc)  # the bag and the bridge checked before anything starts
    extra: dict[str, list[str]] = {}
    if args.baseline:
        if not Path(args.baseline).is_file():
            raise UsageError(f"--baseline {args.baseline}: no such file")
        extra["scour_locator"] = ["-p", f"baseline_file:={Path(args.baseline).resolve()}"]
    params = Path(args.params) if args.params else None
    if params is not None:
        if not params.is_file():
            raise UsageError(f"--params {params}: no such file")
        validate_params_file(params)
    bag = Path(args.bag) if args.bag else None
    if bag is not None and bag.exists() and any(bag.iterdir()):
        raise UsageError(f"--bag {bag}: exists and is not empty (choose another bag name)")
    log_dir.mkdir(parents=True, exist_ok=True)
    path = log_dir / "recording.yaml"
    path.write_text(
        "# written by `scourwatch locate`: the graph it ran\n" + yaml.safe_dump(doc, sort_keys=False)
    )
    options = RunOptions(
        path, params, args.domain_id, log_dir, timeout_s=args.timeout, extra_args=extra, bag=bag,
        rate=args.rate,
    )  # fmt: skip
    return run_and_report(scenario, options, args.alerts_json, str(log_dir), "locate")


def _run_options(args: argparse.Namespace) -> RunOptions:
    """``scourwatch run``'s flags checked (a clear error before anything starts) into RunOptions."""
    from msgs_schema.params import validate_params_file
    from scourwatch.bag.rosbag2 import info as bag_info
    from scourwatch.graph.nodes import RunOptions

    params = Path(args.params) if args.params else None
    if params is not None and not params.is_file():
        raise UsageError(f"--params {params}: no such file")
    if params is not None:
        validate_params_file(params)  # before anything starts: no node dies of it, no partial bag
    domain_of(args, 42)
    if not 0 <= args.max_restarts <= 100:
        raise UsageError(f"--max-restarts {args.max_restarts}: must be 0–100")
    bag = Path(args.bag) if args.bag else None
    if bag is not None and bag.exists() and any(bag.iterdir()):
        raise UsageError(f"--bag {bag}: exists and is not empty (choose another bag name)")
    replay = Path(args.replay) if args.replay else None
    if replay is not None:
        bag_info(replay)  # a clear error now rather than a failed node later
    wrappers = {}
    for item in args.wrap or []:
        name, sep, prefix = item.partition("=")
        if not sep or not name or not prefix.strip():
            raise UsageError(f"--wrap {item!r}: expected NODE=COMMAND, e.g. scour_sensor_S1='ssh host1'")
        wrappers[name] = shlex.split(prefix)
    return RunOptions(
        Path(args.scenario), params, args.domain_id, Path(args.log_dir),
        Path(args.stats_dir) if args.stats_dir else None, args.timeout, bag=bag, replay=replay,
        rate=args.rate, max_restarts=args.max_restarts, wrappers=wrappers,
        foxglove=_host_port(args.foxglove) if args.foxglove else None, secure=_placement(args),
    )  # fmt: skip


def _placement(args: argparse.Namespace) -> Placement | None:
    """``--secure KEYDIR`` with ``--on NODE=HOST`` and ``--as HOST`` (None without --secure)."""
    from scourwatch.security.placement import Placement

    if not args.secure:
        if args.on or args.as_host:
            raise UsageError("--on and --as need --secure KEYDIR")
        return None
    hosts = {}
    for item in args.on or []:
        node, sep, host = item.partition("=")
        if not sep or not node or not host:
            raise UsageError(f"--on {item!r}: expected NODE=HOST, e.g. scour_sensor_S1=s1")
        hosts[node] = host
    return Placement(Path(args.secure), args.as_host or "hub", hosts)


def _host_port(text: str) -> tuple[str, int]:
    """``HOST:PORT``, ``HOST`` or ``:PORT`` (defaults 127.0.0.1 and 8765), checked."""
    host, sep, port = text.rpartition(":") if ":" in text else (text, "", "")
    host = host or "127.0.0.1"
    try:
        number = int(port) if sep and port else 8765
    except ValueError:
        raise UsageError(f"--foxglove {text}: port {port!r} is not a number") from None
    if not 0 <= number <= 65535:
        raise UsageError(f"--foxglove {text}: port must be 0–65535")
    return host, number


def run_status(result: RunResult, log_dir: str) -> int:
    """The exit status of a run, with a line on stderr saying why when it is not 0."""
    if result.interrupted:
        print("scourwatch run: interrupted; every node stopped", file=sys.stderr)
        return 130
    if result.recording_error:
        print(f"scourwatch run: the recording stopped early: {result.recording_error}", file=sys.stderr)
        return 1
    if result.failed:
        print(
            "scourwatch run: node(s) failed: "
            + ", ".join(
                f"{n} ({result.failed_why[n]})" if n in result.failed_why else n for n in result.failed
            )
            + f" (logs in {log_dir})",
            file=sys.stderr,
        )
        return 1
    if result.timed_out:
        print(f"scourwatch run: timed out with {len(result.windows)} passes processed", file=sys.stderr)
        return 1
    if result.alerts_unheard:
        print(
            f"scourwatch run: the locator published {result.locator_counts[1]} alert(s) and this run "
            f"heard {len(result.alerts)}: {result.alerts_unheard} never arrived (logs in {log_dir})",
            file=sys.stderr,
        )
        return 1
    return 0


def cmd_soak(args: argparse.Namespace) -> int:
    """A seeded random-fault soak (or, with --seeds, many), checked: no false alarm, every crash
    restarted, every published message in the bag; with --scour, the scour located in time."""
    from scourwatch.graph.soak import parse_seeds, run_soak, scour_event, soak_scenario

    domain_of(args, 43)
    out = Path(args.out)
    if out.exists() and any(out.iterdir()):
        raise UsageError(f"--out {out}: exists and is not empty")
    try:
        seeds = parse_seeds(args.seeds) if args.seeds else [args.seed]
        for s in seeds:
            soak_scenario(args.passes, s, scour=scour_event(args.passes, s) if args.scour else None)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.workers < 1:
        raise UsageError("--workers must be ≥ 1")
    if args.seeds:
        return _soak_sweep(args, seeds, out)
    scour = scour_event(args.passes, args.seed) if args.scour else None
    doc = soak_scenario(args.passes, args.seed, scour=scour)
    crashes = sum(f["kind"] == "crash" for f in doc["faults"])
    print(
        f"scourwatch soak: {len(doc['passes'])} passes, {len(doc['faults'])} faults "
        f"({crashes} crashes), seed {args.seed}"
        + (f", {scour['depth_m']:g} m at {scour['support']} from pass {scour['from_pass']}" if scour else "")
        + f", in {out}",
        flush=True,
    )
    report = run_soak(
        args.passes, args.seed, out, args.domain_id, on_event=event_printer("soak"), scour=scour
    )
    print(
        f"done in {report.wall_s:.1f} s: {len(report.alerts)} alert(s), {len(report.restarts)} restart(s), "
        f"{len(report.windows_not_used)} window(s) not used, {report.messages_in_bag} messages in the bag"
    )
    for p in report.problems:
        print(f"scourwatch soak: FAIL: {p}", file=sys.stderr)
    return 1 if report.problems else 0


def _soak_sweep(args: argparse.Namespace, seeds: list[int], out: Path) -> int:
    from scourwatch.graph.soak import soak_sweep

    print(f"scourwatch soak: {len(seeds)} seeds × {args.passes} passes, {args.workers} worker(s), in {out}")
    with progress(len(seeds), "soaks", "soaks") as bar:

        def on_soak(r: Any) -> None:
            bar.update(1)
            if r.problems:
                bar.write(f"seed {r.seed}: FAIL: {'; '.join(r.problems)}")

        reports = soak_sweep(seeds, args.passes, out, args.workers, args.scour, progress=on_soak)
    failed = [r.seed for r in reports if r.problems]
    print(f"{len(reports) - len(failed)}/{len(reports)} soaks passed; wrote {out / 'summary.md'}")
    return 1 if failed else 0


def add_run(sub: Any) -> None:
    p = sub.add_parser("run", help="run the whole ROS 2 node graph on a scenario")
    p.add_argument("--scenario", required=True, metavar="FILE", help="scenario YAML (scenarios/default.yaml)")
    p.add_argument("--alerts-json", metavar="OUT", help="write the alerts as a JSON list")
    p.add_argument("--params", metavar="FILE", help="ROS parameters YAML for the nodes (config/params.yaml)")
    p.add_argument(
        "--wrap", action="append", metavar="NODE=COMMAND",
        help="start NODE under COMMAND (another host: 'ssh h1 env …', a namespace: 'ip netns exec h1')",
    )  # fmt: skip
    p.add_argument(
        "--secure", metavar="KEYDIR",
        help="run as hosts of the network in KEYDIR (scourwatch keys): signed alerts, host identities"
        " checked against the CA and CRL by the locator",
    )  # fmt: skip
    p.add_argument(
        "--on", action="append", metavar="NODE=HOST",
        help="--secure: NODE runs as HOST of the key directory (with --wrap to start it there)",
    )  # fmt: skip
    p.add_argument("--as", dest="as_host", metavar="HOST", help="--secure: the host of the other nodes (hub)")
    p.add_argument(
        "--max-restarts", type=int, default=3, metavar="N",
        help="restart a sensor or the locator that dies up to N times (back-off 0.5 s × 2^attempt)",
    )  # fmt: skip
    p.add_argument(
        "--domain-id", type=int, help="DDS domain (default: $ROS_DOMAIN_ID, else 42); DDS stays on localhost"
    )
    p.add_argument(
        "--print-commands", action="store_true",
        help="print the shell commands that start each node by hand (same seeds, same result) and exit",
    )  # fmt: skip
    p.add_argument("--log-dir", default="out/logs", help="where each node's log goes (default out/logs)")
    p.add_argument("--stats-dir", help="nodes write their message counts here")
    p.add_argument("--timeout", type=float, help="give up after this many seconds")
    p.add_argument("--bag", metavar="DIR", help="record every topic to this rosbag2 (MCAP) folder")
    p.add_argument("--replay", metavar="BAG", help="feed the raw sensor topics of BAG instead of simulating")
    p.add_argument("--rate", type=float, default=1.0, help="replay time scale (with --replay; 0 = flat out)")
    p.add_argument(
        "--foxglove", nargs="?", const="127.0.0.1:8765", metavar="HOST:PORT",
        help="serve the topics live to Foxglove's WebSocket (default 127.0.0.1:8765; loopback unless told)",
    )  # fmt: skip
    p.set_defaults(func=cmd_run)


def add_locate(sub: Any) -> None:
    p = sub.add_parser(
        "locate",
        help="decide on a recording: its raw sensor topics through the sensors and the locator, no simulator",
        description="Play a bag of the raw sensor topics (`scourwatch import`, a recording of hardware, or"
        " `run --bag`) through sensor nodes that add nothing to its samples and a locator that finds its"
        " own free-vibration windows, learns its baseline from the first of them (or loads one), and"
        " prints its alerts.",
    )
    p.add_argument("recording", metavar="BAG", help="the bag folder")
    p.add_argument("--bridge", metavar="FILE", help="the bridge file of its sensors (default: the paper's)")
    p.add_argument(
        "--baseline-windows", type=int, default=20, metavar="N",
        help="learn the baseline from the first N usable windows (default 20; the bridge healthy then)",
    )  # fmt: skip
    p.add_argument("--baseline", metavar="FILE", help="load this saved baseline instead of learning one")
    p.add_argument("--params", metavar="FILE", help="ROS parameters YAML for the nodes")
    p.add_argument("--alerts-json", metavar="OUT", help="write the alerts as a JSON list")
    p.add_argument("--bag", metavar="DIR", help="record every topic of the run to this bag folder")
    p.add_argument(
        "--log-dir", default="out/locate",
        help="each node's log, the scenario it ran and the baseline it learnt (default out/locate)",
    )  # fmt: skip
    p.add_argument("--rate", type=float, default=0.0, help="replay time scale (default 0: as fast as taken)")
    p.add_argument("--timeout", type=float, help="give up after this many seconds")
    p.add_argument("--domain-id", type=int, help="DDS domain (default: $ROS_DOMAIN_ID, else 42)")
    p.set_defaults(func=cmd_locate)


def add_soak(sub: Any) -> None:
    p = sub.add_parser("soak", help="seeded random sensor faults on a healthy bridge, checked end to end")
    p.add_argument("--passes", type=int, default=20)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument(
        "--seeds", metavar="A-B", help="a sweep: many seeds (e.g. 1-50 or 3,7,23), a summary table"
    )
    p.add_argument("--scour", action="store_true", help="scour appears half-way (support by seed, 0.5–2 m)")
    p.add_argument("--workers", type=int, default=1, help="soaks run at once in a sweep (default 1)")
    p.add_argument("--out", default="out/soak", help="scenario, logs, stats, bag and soak.json go here")
    p.add_argument("--domain-id", type=int, help="DDS domain (default: $ROS_DOMAIN_ID, else 43)")
    p.set_defaults(func=cmd_soak)
