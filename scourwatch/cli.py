"""The user's door: ``scourwatch <subcommand>``.

Bad input gives one line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import json
import os
import shlex
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, NoReturn

from bridge_model.config import BridgeConfig, ConfigError, ScourState
from msgs_schema.params import ParamError
from scourwatch.bag.rosbag2 import BagError
from scourwatch.progress import progress

if TYPE_CHECKING:
    from scourwatch.launch import RunOptions, RunResult
    from scourwatch.secure import Placement

EXIT_USAGE = 2


class UsageError(Exception):
    """Raised for bad command-line input; reported as one line, exit status 2."""

    def __init__(self, message: str, prog: str = "scourwatch") -> None:
        super().__init__(message)
        self.prog = prog


class _Parser(argparse.ArgumentParser):
    argv: ClassVar[list[str]] = []
    """The command line being parsed (set by ``main``): an unknown flag is named before a missing one."""

    def error(self, message: str) -> NoReturn:
        known = [s for s in self._option_string_actions if s.startswith("--")]
        for tok in _Parser.argv:
            flag = tok.split("=", 1)[0]
            if flag.startswith("--") and flag not in known and self._subparsers is None:
                near = difflib.get_close_matches(flag, known, n=1)
                hint = f" (did you mean {near[0]}?)" if near else ""
                raise UsageError(f"unrecognized argument {flag}{hint}", self.prog)
        raise UsageError(message, self.prog)


def _load_bridge_config(path: str | None) -> BridgeConfig:
    return BridgeConfig.from_yaml(path) if path else BridgeConfig()


def cmd_modes(args: argparse.Namespace) -> int:
    from bridge_model.fem.bridge import assemble
    from bridge_model.fem.modes import solve_modes, summarise
    from bridge_model.fem.postprocess import (
        plot_frequency_change,
        plot_mode_shapes,
        single_case_text,
        solve_cases,
        table4_text,
    )

    config = _load_bridge_config(args.config)
    scour = ScourState.parse(args.scour)
    scour.validate_for(config)
    custom = bool(args.scour)

    if args.json:
        model = assemble(config, scour)
        s = summarise(model)
        print(
            json.dumps(
                {
                    "dof_total": s.dof_total,
                    "dof_active": s.dof_active,
                    "scour": scour.as_dict(),
                    "modes": s.frequencies_hz,
                    "dominant": s.dominant,
                }
            )
        )
    elif custom:
        t0 = time.perf_counter()
        model = assemble(config, scour)
        print(single_case_text(model, summarise(model), scour))
        print(f"(assembly + eigen solve: {time.perf_counter() - t0:.3f} s)")
    else:
        cases = solve_cases(config)
        print(table4_text(cases))

    if args.plot:
        out = Path(args.plot)
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UsageError(f"--plot {out}: cannot create directory: {exc.strerror}") from None
        model = assemble(config, scour)
        modes = solve_modes(model)
        written = [plot_mode_shapes(model, modes, summarise(model, modes), out / "mode_shapes.png")]
        written.append(plot_frequency_change(solve_cases(config), out / "frequency_change.png"))
        for p in written:
            print(f"wrote {p}", file=sys.stderr if args.json else sys.stdout)
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from bridge_model.fem.bridge import assemble
    from bridge_model.fem.modes import summarise
    from scour_sim_node.config import PassSpec, SimulationConfig
    from scour_sim_node.vbi import Pass

    config = _load_bridge_config(args.config)
    scour = ScourState.parse(args.scour)
    spec = PassSpec(
        speed_kmh=args.speed, road_class=args.road, seed=args.seed, scour=scour, mass_factor=args.mass_factor
    )
    sim = SimulationConfig(dt=args.dt, integrator=args.integrator, free_vibration_s=args.free)
    out = Path(args.out)
    if out.suffix != ".npz":
        raise UsageError(f"--out {out}: must end in .npz")
    if not out.parent.exists():
        raise UsageError(f"--out {out}: directory {out.parent} does not exist")
    t0 = time.perf_counter()
    p = Pass(spec, bridge=config, sim=sim)
    with progress(p.n_samples, "simulating", "samples", unit_scale=True, delay=1.0, leave=False) as bar:
        r = p.run(progress=bar.update, block_size=4096)
    wall = time.perf_counter() - t0
    r.save_npz(str(out))
    m = r.meta
    print(
        f"pass: {spec.speed_kmh:g} km/h, road {spec.road_class}, seed {spec.seed}, scour "
        + ", ".join(f"{k} {v:g} m" for k, v in scour.as_dict().items())
    )
    print(
        f"  {m['n_samples']} samples at {m['sample_rate_hz']:g} Hz ({p.duration_s:.2f} s); "
        f"rear axle leaves at {m['departure_time_s']:.3f} s; {m['free_vibration_s']:g} s free after it"
    )
    print(
        f"  VBI: {m['vbi_steps_coupled']} coupled steps, mean {m['vbi_mean_iterations']:.2f} iterations, "
        f"max {m['vbi_max_iterations']}, unconverged {m['vbi_unconverged_steps']}"
    )
    print(f"  wall {wall:.2f} s ({p.duration_s / wall:.0f}× real time, including set-up)")
    print(f"wrote {out}")
    if args.plot:
        eigen = summarise(assemble(config, scour)).frequencies_hz
        from scour_sim_node.plots import plot_pass

        for path in plot_pass(p, r, Path(args.plot), eigen):
            print(f"wrote {path}")
    return 0


def cmd_soak(args: argparse.Namespace) -> int:
    """A seeded random-fault soak (or, with --seeds, many), checked: no false alarm, every crash
    restarted, every published message in the bag; with --scour, the scour located in time."""
    from scourwatch.soak import parse_seeds, run_soak, scour_event, soak_scenario

    _domain(args, 43)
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
        args.passes, args.seed, out, args.domain_id, on_event=_event_printer("soak"), scour=scour
    )
    print(
        f"done in {report.wall_s:.1f} s: {len(report.alerts)} alert(s), {len(report.restarts)} restart(s), "
        f"{len(report.windows_not_used)} window(s) not used, {report.messages_in_bag} messages in the bag"
    )
    for p in report.problems:
        print(f"scourwatch soak: FAIL: {p}", file=sys.stderr)
    return 1 if report.problems else 0


def _soak_sweep(args: argparse.Namespace, seeds: list[int], out: Path) -> int:
    from scourwatch.soak import soak_sweep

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


def _check_domain(domain_id: int) -> None:
    if not 0 <= domain_id <= 101:
        raise UsageError(f"--domain-id {domain_id}: must be 0–101")


def _domain(args: argparse.Namespace, fallback: int) -> int:
    """``--domain-id``, else ``ROS_DOMAIN_ID`` from the environment, else ``fallback``; checked."""
    if args.domain_id is None:
        raw = os.environ.get("ROS_DOMAIN_ID", "").strip()
        if raw:
            try:
                args.domain_id = int(raw)
            except ValueError:
                raise UsageError(f"ROS_DOMAIN_ID={raw!r}: not an integer") from None
            if not 0 <= args.domain_id <= 101:
                raise UsageError(f"ROS_DOMAIN_ID={raw}: must be 0–101")
        else:
            args.domain_id = fallback
    _check_domain(args.domain_id)
    return int(args.domain_id)


def _event_printer(command: str) -> Callable[[str], None]:
    def on_event(text: str) -> None:
        print(f"scourwatch {command}: {text}", file=sys.stderr, flush=True)

    return on_event


def cmd_run(args: argparse.Namespace) -> int:
    from scourwatch.launch import run_graph
    from scourwatch.scenario import Scenario

    scenario = Scenario.from_yaml(args.scenario)  # validated before anything starts
    options = _run_options(args)
    if args.print_commands:
        from scourwatch.launch import by_hand_script

        print(by_hand_script(options))
        return 0
    traffic = scenario.world.traffic
    what = (
        f"traffic stream of {traffic.duration_s:g} s, baseline {scenario.baseline_passes} M1 windows"
        if traffic is not None
        else f"{len(scenario.passes)} passes, baseline {scenario.baseline_passes}"
    )
    print(f"scourwatch run: {what}, domain {args.domain_id}, logs in {args.log_dir}", flush=True)
    try:
        result = run_graph(
            options, on_alert=lambda a: print(a.text(), flush=True), on_event=_event_printer("run")
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if options.bag is not None:
        print(f"bag: {options.bag}")
    if args.alerts_json:
        Path(args.alerts_json).write_text(json.dumps([a.to_json() for a in result.alerts], indent=1))
    bad = [p for p, w in sorted(result.windows.items()) if not w["ok"]]
    if result.interrupted:
        return _run_status(result, args.log_dir)
    if traffic is not None:
        st = result.stream_status
        rates = ", ".join(
            f"{k[len('windows_per_hour_') :]} {v}" for k, v in st.items() if k.startswith("windows_per_hour_")
        )
        print(
            f"done in {result.wall_s:.1f} s: stream told to {result.stream_told_s:.0f} s of "
            f"{traffic.duration_s:g} s, {st.get('windows_used_M1', '0')} M1 windows decided, "
            f"usable windows per hour: {rates or 'none'}; {len(result.alerts)} alert(s)"
            + (f", {len(result.restarts)} restart(s)" if result.restarts else "")
        )
        return _run_status(result, args.log_dir)
    print(
        f"done in {result.wall_s:.1f} s: {len(result.windows)}/{len(scenario.passes)} passes processed, "
        f"{len(result.alerts)} alert(s)"
        + (f", windows not used: {bad}" if bad else "")
        + (f", {len(result.restarts)} restart(s)" if result.restarts else "")
        + (f", lost to a restart: {result.lost_passes}" if result.lost_passes else "")
    )
    return _run_status(result, args.log_dir)


def _run_options(args: argparse.Namespace) -> RunOptions:
    """``scourwatch run``'s flags checked (a clear error before anything starts) into RunOptions."""
    from msgs_schema.params import validate_params_file
    from scourwatch.bag.rosbag2 import info as bag_info
    from scourwatch.launch import RunOptions

    params = Path(args.params) if args.params else None
    if params is not None and not params.is_file():
        raise UsageError(f"--params {params}: no such file")
    if params is not None:
        validate_params_file(params)  # before anything starts: no node dies of it, no partial bag
    _domain(args, 42)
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
    from scourwatch.secure import Placement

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


def _run_status(result: RunResult, log_dir: str) -> int:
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
    return 0


def cmd_bag(args: argparse.Namespace) -> int:
    from scourwatch.bag import rosbag2

    if args.bag_command == "info":
        print(rosbag2.info(args.bag).text())
        return 0
    if args.bag_command == "check":
        report = rosbag2.check(args.bag)
        print(report.text())
        if not report.ok:
            more = f" (+{len(report.problems) - 1} more)" if len(report.problems) > 1 else ""
            print(f"scourwatch: bag check: {report.problems[0]}{more}", file=sys.stderr)
        return 0 if report.ok else 1
    if args.bag_command == "export":
        rows = rosbag2.export_csv(args.bag, args.topic, args.csv)
        print(f"wrote {rows} rows of {args.topic} to {args.csv}")
        return 0
    if args.bag_command == "recover":
        out, kept = rosbag2.recover(args.bag, args.out)
        print(f"recovered {kept} messages into {out}")
        return 0
    raise UsageError(f"bag: unknown command {args.bag_command!r}")


def cmd_plot(args: argparse.Namespace) -> int:
    from scourwatch.bag.plots import plot_bag

    for path in plot_bag(Path(args.bag), Path(args.out)):
        print(f"wrote {path}")
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    import time

    from scourwatch.study import StudyConfig, dask_runner, decide, local_runner, run_study, save_results
    from scourwatch.study_report import write_report

    if args.passes < 1 or args.baseline_passes < 2:
        raise UsageError("study: --passes must be ≥ 1 and --baseline-passes ≥ 2")
    if args.workers is not None and args.workers < 1:
        raise UsageError("study: --workers must be ≥ 1")
    config = StudyConfig(
        passes=args.passes,
        seed=args.seed,
        baseline_passes=args.baseline_passes,
        ssi=not args.no_ssi,
        false_alarm_rate=args.false_alarm_rate,
        truth=args.truth,
        bridges=args.bridges,
    )
    if args.location_odds is not None:
        if not 0.0 <= args.location_odds <= 50.0:
            raise UsageError(f"study: --location-odds {args.location_odds:g}: must be in [0, 50]")
        config = dataclasses.replace(config, location_log10_odds=args.location_odds)
    if args.bridges < 1:
        raise UsageError("study: --bridges must be ≥ 1")
    densities = list(args.noise_density or [])
    try:
        config = dataclasses.replace(
            config,
            noise_density_ug=densities[0] if len(densities) == 1 else 0.0,
            departures=args.departures,
            axle_jitter_s=args.axle_jitter,
        )
        for d in densities:
            if not 0 < d <= 1e5:
                raise ValueError(f"--noise-density {d:g}: must be a positive density in µg/√Hz")
    except ValueError as exc:
        raise UsageError(f"study: {exc}") from None
    out = Path(args.out)
    config = dataclasses.replace(config, seeds_line=_ledger(args, [config.seed], "scourwatch study"))
    t0 = time.perf_counter()
    if args.scheduler:
        runner, name = dask_runner(args.scheduler), f"Dask scheduler {args.scheduler}"
    else:
        runner, name = (
            local_runner(args.workers),
            f"{args.workers or os.cpu_count()} local worker process(es)",
        )
    if len(densities) > 1:
        return _study_sweep(args, config, densities, runner, name, out, t0)
    if args.decide:
        results = _saved_passes(Path(args.decide), config)
    else:
        try:
            results = run_study(config, runner, progress=not args.quiet)
        except RuntimeError as exc:
            print(f"scourwatch study: {exc}", file=sys.stderr)
            return EXIT_USAGE
    out.mkdir(parents=True, exist_ok=True)
    if not args.decide or Path(args.decide).resolve() != (out / "passes.json").resolve():
        save_results(results, out / "passes.json")
    outcomes = decide(results, config, workers=args.workers)
    wall = time.perf_counter() - t0
    payload = write_report(
        out, config, results, outcomes, wall, name, with_fig13=not args.no_fig13,
        other_tables=_other_tables(args.compare_with),
    )  # fmt: skip
    s = payload["summary"]
    rates = ", ".join(f"{d} m {100 * v['rate']:.1f} %" for d, v in s["located_per_depth"].items())
    print(
        f"{len(outcomes)} test passes in {wall:.0f} s: located {rates}; false alarms "
        f"{s['false_alarms']}/{s['healthy_passes']}; depth ±0.25 m {100 * s['depth_within_0.25m']:.0f} %"
    )
    print(f"wrote {out / 'report.md'}")
    return 0


def _ledger(args: argparse.Namespace, seeds: list[int], tool: str) -> str:
    """The report's seed sentence from the ledger as it stood, then this run added to it."""
    import shlex

    from scourwatch import provenance

    line = provenance.freshness(seeds)
    provenance.record(seeds, args.seed_role, f"{tool} {shlex.join(sys.argv[2:])}".strip())
    return line


def _other_tables(dirs: list[str]) -> dict[int, dict[str, dict[str, float]]]:
    """``--compare-with``: each study directory's seed and its identification scatter table."""
    out = {}
    for d in dirs:
        path = Path(d) / "results.json"
        try:
            res = json.loads(path.read_text())
            out[int(res["config"]["seed"])] = res["scatter_percent"]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise UsageError(f"study: --compare-with {d}: not a study's output ({exc!r})") from None
    return out


def _saved_passes(path: Path, config: Any) -> list[Any]:
    """A saved study's passes (``--decide``), checked against the flags: the same seed's jobs."""
    from scourwatch.study import draw_jobs, load_results

    try:
        results = load_results(path)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise UsageError(f"study: --decide {path}: not a study's passes.json ({exc!r})") from None
    want = [(j.index, j.role, j.seed, tuple(j.depths_m)) for j in draw_jobs(config)]
    got = [(r.job.index, r.job.role, r.job.seed, tuple(r.job.depths_m)) for r in results]
    if want != got:
        raise UsageError(
            f"study: --decide {path}: its passes are not this study's (other --seed, --passes, --bridges"
            " or --truth than the run that saved them)"
        )
    return results


def _study_sweep(
    args: argparse.Namespace,
    config: Any,
    densities: list[float],
    runner: Any,
    name: str,
    out: Path,
    t0: float,
) -> int:
    """``scourwatch study --noise-density A B …``: the same passes at each density."""
    import time

    from scourwatch.study import run_sweep, save_results
    from scourwatch.study_report import write_sweep_report

    try:
        points = run_sweep(config, densities, runner, progress=not args.quiet, workers=args.workers)
    except RuntimeError as exc:
        print(f"scourwatch study: {exc}", file=sys.stderr)
        return EXIT_USAGE
    out.mkdir(parents=True, exist_ok=True)
    for p in points:
        save_results(p.results, out / f"passes_{p.noise_density_ug:g}ug.json")
    wall = time.perf_counter() - t0
    payload = write_sweep_report(out, config, points, wall, name)
    for p in payload["points"]:
        rates = ", ".join(f"{d} m {100 * v['rate']:.0f} %" for d, v in p["located_per_depth"].items())
        dep = p["departures"]
        print(
            f"{p['noise_density_ug']:g} µg/√Hz: located {rates}; false alarms {p['false_alarms']}/"
            f"{p['healthy_passes']}; departures within ±{dep['tolerance_s']:g} s: accelerometers "
            f"{100 * dep['accelerometers']['within_share']:.0f} %, "
            f"axle {100 * dep['axle']['within_share']:.0f} %"
        )
    print(f"wrote {out / 'report.md'} in {wall:.0f} s")
    return 0


def _add_modes(sub: Any) -> None:
    p = sub.add_parser("modes", help="eigen analysis: the paper's Table 4, or one scour state")
    p.add_argument(
        "--scour",
        action="append",
        metavar="SUPPORT=DEPTH",
        help="scour depth in metres at lhs, pier, rhs or all (repeatable), e.g. --scour pier=2",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object for the scour state")
    p.add_argument("--plot", metavar="DIR", help="write mode-shape and frequency-change PNGs to DIR")
    p.add_argument("--config", metavar="FILE", help="bridge model YAML (defaults: SPEC §1)")
    p.set_defaults(func=cmd_modes)


def _add_simulate(sub: Any) -> None:
    p = sub.add_parser("simulate", help="one vehicle pass over the bridge (VBI), saved as .npz")
    p.add_argument("--speed", type=float, default=30.0, help="vehicle speed, km/h (default 30)")
    p.add_argument("--road", default="A", help="ISO 8608 road class A–E, or smooth (default A)")
    p.add_argument("--scour", action="append", metavar="SUPPORT=DEPTH", help="scour depth, m (repeatable)")
    p.add_argument("--seed", type=int, default=0, help="seed of the road profile (default 0)")
    p.add_argument("--mass-factor", type=float, default=1.0, help="truck masses × this (default 1)")
    p.add_argument("--dt", type=float, default=0.001, help="integration step, s (default 0.001)")
    p.add_argument("--free", type=float, default=32.0, help="free vibration after departure, s (default 32)")
    p.add_argument("--integrator", default="wilson", help="wilson (θ = 1.4) or newmark")
    p.add_argument("--out", required=True, metavar="FILE.npz", help="where to write the pass")
    p.add_argument("--plot", metavar="DIR", help="write history, spectrum and vehicle/road PNGs to DIR")
    p.add_argument("--config", metavar="FILE", help="bridge model YAML (defaults: SPEC §1)")
    p.set_defaults(func=cmd_simulate)


def _add_run(sub: Any) -> None:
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


def _add_soak(sub: Any) -> None:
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


def _add_bag(sub: Any) -> None:
    p = sub.add_parser("bag", help="inspect, check, export or recover a recorded bag")
    bag_sub = p.add_subparsers(dest="bag_command", required=True, parser_class=_Parser)
    b = bag_sub.add_parser("info", help="topics, types, counts, duration, size (like ros2 bag info)")
    b.add_argument("bag")
    b = bag_sub.add_parser("check", help="CRCs, summary, index, readable to the end; exit 1 on a problem")
    b.add_argument("bag")
    b = bag_sub.add_parser("export", help="one topic to CSV (a row per sample for acceleration blocks)")
    b.add_argument("bag")
    b.add_argument("--topic", required=True)
    b.add_argument("--csv", required=True, metavar="FILE")
    b = bag_sub.add_parser("recover", help="write a valid bag of every complete chunk of a damaged one")
    b.add_argument("bag")
    b.add_argument("--out", help="the recovered bag (default BAG_recovered)")
    p.set_defaults(func=cmd_bag)


def _add_study(sub: Any) -> None:
    p = sub.add_parser("study", help="randomised passes: location rate per depth, false alarms, report.md")
    p.add_argument("--passes", type=int, default=300, help="randomised test passes (default 300)")
    p.add_argument("--baseline-passes", type=int, default=30, help="healthy passes first (default 30)")
    p.add_argument("--seed", type=int, default=0, help="seed of every draw (default 0)")
    p.add_argument("--out", required=True, metavar="DIR", help="report.md, plots and results.json go here")
    p.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the passes on this Dask scheduler instead")
    p.add_argument(
        "--false-alarm-rate", type=float, default=0.001, help="target per healthy pass (default 0.001)"
    )
    p.add_argument(
        "--truth",
        choices=("design", "random"),
        default="design",
        help="design: every pass on the design model, depths on the 0.5 m grid; random: the field is "
        "not the model — --bridges bridges drawn (soil ×0.8–1.25, E ×0.9–1.1, mass ×0.95–1.05, either "
        "soil profile), each with its own baseline, depths half continuous (default design)",
    )
    p.add_argument("--bridges", type=int, default=10, help="bridges drawn with --truth random (default 10)")
    p.add_argument(
        "--seed-role",
        choices=("tuning", "report", "test"),
        default="test",
        help="what this run is to the seed ledger docs/seeds.json (tuning: settings are chosen on it;"
        " report: a committed report; default test); the report's header says whether the seed is fresh",
    )
    p.add_argument(
        "--noise-density",
        type=float,
        nargs="+",
        metavar="UG",
        help="noise density on every channel, µg/√Hz, instead of each pass's SNR; several values: a sweep "
        "(the same passes at each density, its own baseline each; report.md and sweep.png)",
    )
    p.add_argument(
        "--departures",
        choices=("accelerometers", "axle"),
        default="accelerometers",
        help="where windows start: each sensor's own departure, or the deck-end axle detector's "
        "(both are reported; default accelerometers)",
    )
    p.add_argument(
        "--axle-jitter",
        type=float,
        default=0.002,
        metavar="S",
        help="axle detector timing σ, s (default 0.002)",
    )
    p.add_argument(
        "--location-odds",
        type=float,
        default=None,
        metavar="LOG10",
        help="name a support set only at 10^LOG10 to 1 against its best rival (default: the locator's"
        " location_log10_odds, 1)",
    )
    p.add_argument(
        "--decide",
        metavar="PASSES_JSON",
        help="take the decisions again on the passes a study saved (its passes.json), without simulating"
        " them again: the same flags as that study (seed, passes, bridges, truth), other decision settings",
    )
    p.add_argument(
        "--compare-with",
        nargs="+",
        default=[],
        metavar="DIR",
        help="other studies' output directories (their results.json): the pencil/FFT/SSI comparisons"
        " are judged over their seeds and this one together (min–max over seeds)",
    )
    p.add_argument("--no-ssi", action="store_true", help="skip the pyoma2 SSI-cov comparison")
    p.add_argument("--no-fig13", action="store_true", help="skip rebuilding the paper's Fig. 13")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_study)


def cmd_campaign(args: argparse.Namespace) -> int:
    from scour_sim_node.site import SiteConfig
    from scourwatch.campaign import CampaignConfig, ScourEvent, run_campaign, save
    from scourwatch.campaign_report import write_report

    if args.workers is not None and args.workers < 1:
        raise UsageError("campaign: --workers must be ≥ 1")
    site = SiteConfig.from_yaml(args.site)
    event = ScourEvent.parse(args.scour_event) if args.scour_event else None
    config = CampaignConfig(
        site,
        days=args.days,
        seed=args.seed,
        start_day_of_year=args.start_day_of_year,
        windows_per_day=args.windows_per_day,
        event=event,
        train_days=args.train_days,
        noise_density_ug=args.noise_density,
        compensation=args.compensation,
        false_alarm_rate=args.false_alarm_rate,
        persist=args.persist,
        library_passes=args.library_passes,
    )
    if args.write_scenario:
        import yaml

        from scourwatch.campaign import graph_scenario

        doc = graph_scenario(config)
        header = (
            "# A campaign played through the graph (`scourwatch run --scenario THIS`), written by\n"
            f"# scourwatch {' '.join(_Parser.argv)}\n"
        )
        Path(args.write_scenario).write_text(header + yaml.safe_dump(doc, sort_keys=False))
        print(f"wrote {args.write_scenario}: {len(doc['passes'])} passes over {config.days} days")
        return 0
    if not args.out:
        raise UsageError("campaign: --out DIR is required (or --write-scenario FILE)")
    out = Path(args.out)

    def say(text: str) -> None:
        if not args.quiet:
            print(text, file=sys.stderr, flush=True)

    try:
        run = run_campaign(config, args.workers, say, args.scheduler)
    except (ValueError, RuntimeError) as exc:
        print(f"scourwatch campaign: {exc}", file=sys.stderr)
        return EXIT_USAGE
    res = save(run, out)
    write_report(out, run, res, _Parser.argv)
    delay = res["detection_delay_days"]
    print(
        f"{res['days']} days, {res['windows_used']} windows in {res['timing_s']['total']:.0f} s "
        f"({res['seconds_per_day']:.2f} s/day): {res['false_alarms']} false alarm(s)"
        f" with {res['compensation']}"
        + (f"; detection delay from 0.5 m {delay['0.5m']} d, from 1 m {delay['1m']} d" if event else "")
        + "; "
        + ", ".join(f"{m} {v['alarm_windows_before_event']} alarm windows" for m, v in res["models"].items())
    )
    print(f"wrote {out / 'report.md'}")
    return 0


def _add_campaign(sub: Any) -> None:
    from locator_node.compensate import MODELS

    p = sub.add_parser(
        "campaign",
        help="days of site weather through the locator's cores in time order: false alarms, scour events",
    )
    p.add_argument(
        "--site", required=True, metavar="FILE", help="site YAML (sites/mild.yaml, sites/continental.yaml)"
    )
    p.add_argument("--days", type=int, required=True, help="campaign length, days")
    p.add_argument(
        "--start-day-of-year", type=float, default=0.0, metavar="D", help="0 = 1 January (default 0)"
    )
    p.add_argument(
        "--windows-per-day", type=int, default=8, metavar="W", help="usable windows a day (default 8)"
    )
    p.add_argument(
        "--scour-event",
        metavar="SUPPORT:DEPTH_M:START_DAY:RAMP_DAYS",
        help="scour at lhs/pier/rhs from campaign day START_DAY (0 = the first day), deepening"
        " linearly to DEPTH_M over RAMP_DAYS",
    )
    p.add_argument(
        "--train-days", type=float, default=28.0, metavar="T", help="training period, days (default 28)"
    )
    p.add_argument("--seed", type=int, required=True, help="seed of every draw")
    p.add_argument(
        "--out", metavar="DIR", help="results.json, report.md, plots (required unless --write-scenario)"
    )
    p.add_argument(
        "--write-scenario",
        metavar="FILE",
        help="write this campaign as a scenario the graph plays (one VBI pass per window) and stop",
    )
    p.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="identify on this Dask scheduler instead")
    p.add_argument(
        "--noise-density", type=float, default=1.0, metavar="UG", help="accelerometers, µg/√Hz (default 1)"
    )
    p.add_argument(
        "--compensation", choices=MODELS, default="hinge-lag", help="default model (all are compared)"
    )
    p.add_argument("--false-alarm-rate", type=float, default=1e-6, help="per alert run (default 1e-6)")
    p.add_argument(
        "--persist", type=int, default=2, help="consecutive alarming windows for an alert (default 2)"
    )
    p.add_argument(
        "--library-passes", type=int, default=24, help="VBI passes whose departure states ring the windows"
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=cmd_campaign)


def _add_plot(sub: Any) -> None:
    p = sub.add_parser("plot", help="spectra of each free-vibration window and the frequency-shift chart")
    p.add_argument("bag")
    p.add_argument("--out", required=True, metavar="DIR")
    p.set_defaults(func=cmd_plot)


def cmd_echo(args: argparse.Namespace) -> int:
    """Print a contract topic's messages as YAML (its QoS: a late subscriber gets latched alerts)."""
    from scourwatch.echo import contract_topic, echo

    try:
        contract_topic(args.topic)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.count is not None and args.count < 1:
        raise UsageError(f"--count {args.count}: must be ≥ 1")
    if args.timeout is not None and not args.timeout > 0:
        raise UsageError(f"--timeout {args.timeout}: must be > 0")
    from msgs_schema.signing import load_trusted
    from scourwatch.secure import trusted_signers_file

    try:
        trusted = load_trusted(trusted_signers_file(args.trust))
    except ValueError as exc:
        raise UsageError(f"--trust: {exc}") from None
    got = echo(
        args.topic, _domain(args, 42), args.count, args.timeout, arrays=not args.no_arr,
        out=lambda text: print(text, flush=True), trusted=trusted,
    )  # fmt: skip
    if args.count is not None and got < args.count:
        print(
            f"scourwatch echo: {got}/{args.count} message(s) on {args.topic} before the timeout",
            file=sys.stderr,
        )
        return 1
    return 0


def cmd_topics(args: argparse.Namespace) -> int:
    """Topics on the domain: types, publishers, subscribers, rates heard (like ros2 topic list -v)."""
    from scourwatch.echo import topics

    if not args.listen > 0:
        raise UsageError(f"--listen {args.listen}: must be > 0")
    found = topics(_domain(args, 42), args.listen)
    if not found:
        print(f"no topics heard on domain {args.domain_id} in {args.listen:g} s", file=sys.stderr)
        return 1
    width = max(len(t.name) for t in found)
    for t in found:
        rate = "" if t.rate_hz != t.rate_hz else f"{t.rate_hz:8.1f} Hz"
        print(f"{t.name:<{width}}  {', '.join(t.types):<40} {t.publishers} pub {t.subscribers} sub {rate}")
    return 0


def cmd_env(args: argparse.Namespace) -> int:
    """The exports that keep a user's own rclpy process on this host, as the graph's nodes are."""
    from scourwatch.launch import export_lines, shell_exports

    if args.secure:
        from scourwatch.secure import joiner_env

        if not args.plan:
            raise UsageError(
                "--secure needs --plan LOG_DIR/tls/plan.json (written by scourwatch run --secure)"
            )
        d = Path(args.secure)
        host_dir = d / "hosts" / (args.as_host or "hub") if (d / "hosts").is_dir() else d
        try:
            exports = joiner_env(host_dir, Path(args.plan), args.port)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        print('# eval "$(scourwatch env --secure …)": your own rclpy process then joins the run over TLS')
        print("\n".join(export_lines({"ROS_DOMAIN_ID": str(_domain(args, 42)), **exports})))
        return 0
    print('# eval "$(scourwatch env)": your own rclpy process then stays on loopback, on this domain')
    print("\n".join(shell_exports(_domain(args, 42))))
    return 0


def _add_ros_tools(sub: Any) -> None:
    p = sub.add_parser(
        "echo", help="print a topic's messages as YAML (the contract's QoS), like ros2 topic echo"
    )
    p.add_argument("topic", help="a topic of the contract, e.g. /scour/alerts")
    p.add_argument(
        "--count", type=int, metavar="N", help="exit after N messages (exit 1 if fewer by --timeout)"
    )
    p.add_argument("--timeout", type=float, metavar="S", help="give up after S seconds")
    p.add_argument("--no-arr", action="store_true", help="print arrays as their length (sample blocks)")
    p.add_argument(
        "--trust", metavar="FILE|DIR",
        help="verify alerts against these signers (alert_signers.json, or a host directory holding it;"
        " default: this machine's local signer, the one `scourwatch run` signs with)",
    )  # fmt: skip
    p.add_argument("--domain-id", type=int, help="DDS domain (default: $ROS_DOMAIN_ID, else 42)")
    p.set_defaults(func=cmd_echo)
    p = sub.add_parser("topics", help="topics on the domain: types, publishers, subscribers, rates")
    p.add_argument("--listen", type=float, default=3.0, metavar="S", help="listen this long (default 3 s)")
    p.add_argument("--domain-id", type=int, help="DDS domain (default: $ROS_DOMAIN_ID, else 42)")
    p.set_defaults(func=cmd_topics)
    p = sub.add_parser("env", help="the exports that keep your own rclpy process on loopback")
    p.add_argument("--domain-id", type=int, help="DDS domain (default: $ROS_DOMAIN_ID, else 42)")
    p.add_argument("--secure", metavar="KEYDIR", help="join a --secure run over TLS as a host of KEYDIR")
    p.add_argument("--as", dest="as_host", metavar="HOST", help="--secure: the host you are (default hub)")
    p.add_argument("--plan", metavar="PLAN", help="--secure: the run's LOG_DIR/tls/plan.json")
    p.add_argument(
        "--port", type=int, metavar="N", help="--secure: your TCP port (default: after the plan's)"
    )
    p.set_defaults(func=cmd_env)


def cmd_keys(args: argparse.Namespace) -> int:
    from scourwatch.keys import KeyDir, KeysError

    keys = KeyDir(args.dir)
    try:
        if args.keys_command == "init":
            cert = keys.init(args.name, args.days)
            print(
                f"CA {cert.subject.rfc4514_string()} in {keys.ca_dir} (its key 0600: keep it on this machine)"
            )
        elif args.keys_command == "issue":
            out = keys.issue(args.host, tuple(args.ip), args.days)
            print(f"{args.host}: key (0600) and certificate in {out}; copy that directory to {args.host}")
        elif args.keys_command == "revoke":
            row = keys.revoke(args.host)
            print(
                f"{args.host}: certificate {row.serial:x} revoked at {row.revoked_at}; "
                f"hand {keys.ca_dir / 'crl.pem'} to every host (copied into each host directory here)"
            )
        else:  # list
            for r in keys.index():
                state = f"revoked {r.revoked_at}" if r.revoked_at else f"valid to {r.not_after}"
                print(f"{r.host:24s} {r.serial:x}  {state}")
    except KeysError as exc:
        print(f"scourwatch keys: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    return 0


def _add_keys(sub: Any) -> None:
    p = sub.add_parser("keys", help="the network's CA: per-host TLS keys and certificates, revocation")
    keys_sub = p.add_subparsers(dest="keys_command", required=True, parser_class=_Parser)
    k = keys_sub.add_parser("init", help="make the CA in DIR (its key 0600, a certificate, an empty CRL)")
    k.add_argument("dir", type=Path, metavar="DIR")
    k.add_argument("--name", default="scourwatch network CA", help="the CA's common name")
    k.add_argument("--days", type=int, default=3650, help="the CA certificate's validity (default 3650)")
    k = keys_sub.add_parser("issue", help="a host's key and certificate, in DIR/hosts/HOST")
    k.add_argument("dir", type=Path, metavar="DIR")
    k.add_argument("host", metavar="HOST", help="the host's DNS name (the certificate's CN and SAN)")
    k.add_argument("--ip", action="append", default=[], metavar="ADDR", help="an IP address SAN (repeatable)")
    k.add_argument("--days", type=int, default=365, help="validity (default 365)")
    k = keys_sub.add_parser("revoke", help="revoke HOST's certificate: a new CRL for every host")
    k.add_argument("dir", type=Path, metavar="DIR")
    k.add_argument("host", metavar="HOST")
    k = keys_sub.add_parser("list", help="every certificate issued, in force or revoked")
    k.add_argument("dir", type=Path, metavar="DIR")
    p.set_defaults(func=cmd_keys)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="scourwatch", description="Locate bridge scour from vehicle-induced vibration.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    _add_modes(sub)
    _add_simulate(sub)
    _add_run(sub)
    _add_soak(sub)
    _add_bag(sub)
    _add_study(sub)
    _add_campaign(sub)
    _add_plot(sub)
    _add_ros_tools(sub)
    _add_keys(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    _Parser.argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(argv)
        func: Callable[[argparse.Namespace], int] = args.func
        return func(args)
    except UsageError as exc:
        print(f"{exc.prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except (ConfigError, BagError, ParamError) as exc:
        print(f"scourwatch: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("scourwatch: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
