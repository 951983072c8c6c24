"""``study`` and ``campaign``: randomised passes and year-long campaigns, with their reports."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from bridge_model.config import ConfigError
from scourwatch.cli.common import EXIT_USAGE, Parser, UsageError, ledger_line

STUDY_FLAGS = {
    "passes": "--passes", "baseline_passes": "--baseline-passes", "bridges": "--bridges",
    "location_log10_odds": "--location-odds", "noise_density_ug": "--noise-density",
    "axle_jitter_s": "--axle-jitter", "departures": "--departures", "truth": "--truth",
}  # fmt: skip
"""StudyConfig's fields as the flags that set them."""


@contextlib.contextmanager
def study_flags() -> Iterator[None]:
    """A StudyConfig error as the user typed it: ``study: --passes = 0: must be ≥ 1``."""
    try:
        yield
    except ConfigError as exc:
        field, _, rest = str(exc).partition(" = ")
        raise UsageError(
            f"study: {STUDY_FLAGS.get(field, field)} = {rest}" if rest else f"study: {exc}"
        ) from None


def cmd_study(args: argparse.Namespace) -> int:

    from scourwatch.studies.decisions import decide
    from scourwatch.studies.study import StudyConfig, dask_runner, local_runner, run_study, save_results
    from scourwatch.studies.study_report import write_report

    if args.workers is not None and args.workers < 1:
        raise UsageError("study: --workers must be ≥ 1")
    densities = list(args.noise_density or [])
    # StudyConfig checks every value (its error names the flag here); a sweep's densities too,
    # before anything runs.
    with study_flags():
        config = StudyConfig(
            passes=args.passes,
            seed=args.seed,
            baseline_passes=args.baseline_passes,
            ssi=not args.no_ssi,
            false_alarm_rate=args.false_alarm_rate,
            truth=args.truth,
            bridges=args.bridges,
            noise_density_ug=densities[0] if len(densities) == 1 else 0.0,
            departures=args.departures,
            axle_jitter_s=args.axle_jitter,
            **({} if args.location_odds is None else {"location_log10_odds": args.location_odds}),
        )
        for d in densities:
            dataclasses.replace(config, noise_density_ug=d)
    out = Path(args.out)
    config = dataclasses.replace(config, seeds_line=ledger_line(args, [config.seed], "scourwatch study"))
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
    from scourwatch.studies.study import draw_jobs, load_results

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

    from scourwatch.studies.study import save_results
    from scourwatch.studies.study_report import write_sweep_report
    from scourwatch.studies.sweep import run_sweep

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


def add_study(sub: Any) -> None:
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
    from scourwatch.studies.campaign import CampaignConfig, ScourEvent, run_campaign
    from scourwatch.studies.campaign_report import write_report
    from scourwatch.studies.campaign_results import save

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

        from scourwatch.studies.campaign import graph_scenario

        doc = graph_scenario(config)
        header = (
            "# A campaign played through the graph (`scourwatch run --scenario THIS`), written by\n"
            f"# scourwatch {' '.join(Parser.argv)}\n"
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
    write_report(out, run, res, Parser.argv)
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


def add_campaign(sub: Any) -> None:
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


def add_campaigns(sub: Any) -> None:
    from scour_sim_node.site import SHIPPED as SITES

    p = sub.add_parser(
        "campaigns", help="the campaign study: healthy years and scour events on fresh seeds, report.md"
    )
    p.add_argument("--out", type=Path, default=Path("docs/campaign"), help="report.md and summary.json")
    p.add_argument(
        "--runs", type=Path, default=Path("out/campaigns"), help="one JSON per campaign (a rerun resumes)"
    )
    p.add_argument("--healthy-seeds", type=int, nargs="*", default=[4401, 4402, 4403])
    p.add_argument("--event-seeds", type=int, nargs="*", default=list(range(4501, 4511)))
    p.add_argument(
        "--seed-role", choices=("tuning", "report", "test"), default="report", help="for the seed ledger"
    )
    p.add_argument("--workers", type=int, default=2)
    p.add_argument(
        "--sites", nargs="+", choices=SITES, default=list(SITES), help="healthy years on these sites"
    )
    p.add_argument("--only", choices=("healthy", "events", "all"), default="all")
    p.add_argument(
        "--report-only",
        action="store_true",
        help="write the report from the campaigns already run (none run now)",
    )
    p.set_defaults(func=cmd_campaigns)


def cmd_campaigns(args: argparse.Namespace) -> int:
    from scourwatch.studies.campaign_study import study_campaigns

    return study_campaigns(
        args.out, args.runs, args.healthy_seeds, args.event_seeds, args.seed_role, args.workers,
        tuple(args.sites), args.only, args.report_only,
    )  # fmt: skip


def add_traffic(sub: Any) -> None:
    p = sub.add_parser("traffic", help="the traffic study: departures and usable windows read from streams")
    p.add_argument("--out", type=Path, default=Path("docs/traffic"))
    p.add_argument("--seed", type=int, default=2026, help="the stream seed (the detector was tuned on 7)")
    p.add_argument(
        "--seed-role", choices=("tuning", "report", "test"), default="report", help="for the seed ledger"
    )
    p.add_argument("--duration-s", type=float, default=7200.0)
    p.add_argument("--vehicles-per-hour", type=float, default=300.0)
    p.add_argument("--densities", type=float, nargs="+", default=[1.0, 10.0], help="µg/√Hz")
    p.add_argument("--sweep", type=float, nargs="*", default=[30.0, 60.0, 120.0, 300.0, 600.0])
    p.add_argument("--sweep-duration-s", type=float, default=1800.0)
    p.set_defaults(func=cmd_traffic)


def cmd_traffic(args: argparse.Namespace) -> int:
    from scourwatch.studies.traffic_study import TrafficStudy, run_traffic_study

    for name in ("duration_s", "vehicles_per_hour", "sweep_duration_s"):
        if not getattr(args, name) > 0:
            raise UsageError(
                f"--{name.replace('_', '-')} {getattr(args, name)}: must be > 0", "scourwatch traffic"
            )
    if any(not d > 0 for d in args.densities) or any(not r > 0 for r in args.sweep):
        raise UsageError("--densities and --sweep: every value must be > 0", "scourwatch traffic")
    study = TrafficStudy(args.seed, args.duration_s, args.vehicles_per_hour, tuple(args.densities),
                         tuple(args.sweep), args.sweep_duration_s)  # fmt: skip
    stream_seeds = [args.seed + k for k in range(len(args.sweep) + 1)]
    line = ledger_line(args, stream_seeds, "scourwatch traffic")
    run_traffic_study(study, args.out, line)
    print(f"wrote {args.out / 'report.md'}")
    return 0
