"""A seeded fault soak: a healthy bridge, randomised traffic, and random sensor faults on every pass.

``soak_scenario`` draws the scenario (passes and faults) from one seed, so a soak that found a bug
replays exactly. The first ``baseline`` passes are clean (the locator learns from them); every
later pass gets up to two faults on random sensors, at most ``max_crashes`` of them crashes (each
on a different sensor, within the launcher's restart budget).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from bridge_model.names import SENSOR_NAMES, SUPPORTS
from msgs_schema import contract
from msgs_schema.records import Alert
from scourwatch.bag.rosbag2 import info as bag_info
from scourwatch.graph.launch import run_graph
from scourwatch.graph.nodes import RunOptions
from scourwatch.studies import parallel
from sensor_nodes.faults import KINDS

SENSORS = SENSOR_NAMES


SCOUR_DEPTHS_M = (0.5, 1.0, 1.5, 2.0)
"""Depths a scour soak draws from (issue 18: 0.5–2 m)."""


def scour_event(passes: int, seed: int) -> dict[str, Any]:
    """The scour a scour soak of this seed meets: support by seed (lhs, pier, rhs in turn), a depth
    drawn from SCOUR_DEPTHS_M, appearing half-way and staying."""
    rng = np.random.default_rng([seed, 18])
    return {
        "support": SUPPORTS[seed % len(SUPPORTS)],
        "depth_m": float(rng.choice(SCOUR_DEPTHS_M)),
        "from_pass": passes // 2,
    }


HEALTHY_BASELINE_PASSES = 3
"""Clean passes a healthy soak's locator learns from (the default scenario's)."""
SCOUR_BASELINE_PASSES = 6
"""Clean passes a scour soak's locator learns from. 0.5 m of scour moves M1 by ≈ 0.26 %, 6–30 σ of
one window; with 3 baseline windows M1's t threshold at the 0.1 % false-alarm rate is 22 σ (2 dof),
with 6 it is 5.9 σ (5 dof): a 3-pass baseline cannot promise 0.5 m within two passes (issue 18)."""


def soak_scenario(
    passes: int = 20,
    seed: int = 0,
    baseline: int | None = None,
    max_crashes: int = 2,
    scour: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The soak's scenario document: passes and faults drawn from ``seed``; with ``scour``
    (``scour_event``), that support scoured from its pass on. ``baseline`` defaults to
    HEALTHY_BASELINE_PASSES, or SCOUR_BASELINE_PASSES with scour."""
    if baseline is None:
        baseline = HEALTHY_BASELINE_PASSES if scour is None else SCOUR_BASELINE_PASSES
    if passes <= baseline or baseline < 2:
        raise ValueError(f"passes = {passes}, baseline = {baseline}: need passes > baseline ≥ 2")
    if scour is not None and not baseline < scour["from_pass"] < passes:
        raise ValueError(
            f"scour from pass {scour['from_pass']}: must come after the {baseline}-pass baseline, within"
            f" the soak (a scour soak needs ≥ {2 * baseline + 2} passes)"
        )
    rng = np.random.default_rng(seed)
    plan: list[dict[str, Any]] = [
        {"speed_kmh": round(float(rng.uniform(60, 100)), 1), "road_class": str(rng.choice(["A", "B"]))}
        for _ in range(passes)
    ]
    if scour is not None:
        for entry in plan[scour["from_pass"] :]:
            entry["scour"] = {scour["support"]: scour["depth_m"]}
    faults: list[dict[str, Any]] = []
    crashed: set[str] = set()
    kinds = [k for k in KINDS if k != "crash"]
    for p in range(baseline, passes):
        for _ in range(int(rng.integers(0, 3))):
            sensor = str(rng.choice(SENSORS))
            kind = str(rng.choice([*kinds, "crash"]))
            if kind == "crash":
                if len(crashed) >= max_crashes or sensor in crashed:
                    continue
                crashed.add(sensor)
            f: dict[str, Any] = {"sensor": sensor, "kind": kind, "pass": p}
            f["at_s"] = round(float(rng.uniform(2.0, 14.0)), 2)
            f["duration_s"] = round(float(rng.uniform(0.05, 2.0)), 2)
            if kind == "clip":
                f["value"] = round(float(rng.uniform(0.2, 0.6)), 2)
            elif kind == "clock_jump":
                f["value"] = round(float(rng.choice([-1.0, 1.0]) * rng.uniform(0.01, 1.0)), 3)
            faults.append(f)
    return {
        "seed": seed,
        "free_vibration_s": 8,
        "snr": 10,
        "baseline_passes": baseline,
        "passes": plan,
        "faults": faults,
    }


def published_totals(stats: dict[str, dict[str, Any]]) -> dict[str, int]:
    """Per topic, what every node's lives published (stats files ``node.json``, ``node.lifeN.json``)."""
    totals: dict[str, int] = {}
    for st in stats.values():
        for topic, n in st.get("published", {}).items():
            totals[topic] = totals.get(topic, 0) + int(n)
    return totals


LOCATE_WITHIN_PASSES = 2
"""A scour soak's scour must be alerted, naming its support, within this many passes of appearing."""


def verdict(
    alerts: list[Alert],
    crashes: int,
    restarts: int,
    failed: list[str],
    published: dict[str, int],
    recorded: dict[str, int],
    scour: dict[str, Any] | None = None,
) -> list[str]:
    """What the soak got wrong ([] = passed): a false alarm (an alert before the scour, or naming a
    support that is not scoured), scour not alerted within LOCATE_WITHIN_PASSES, a crash not
    restarted or a node failed, a message published but not in the bag. /diagnostics is left out:
    the recorder's own last status is published after it stopped recording."""
    problems = []
    for a in alerts:
        if scour is None or a.pass_id < scour["from_pass"]:
            problems.append(f"false alarm: pass {a.pass_id} at {a.location}")
        elif set(a.supports) - {scour["support"]}:  # undetermined (names none) is no wrong support
            problems.append(
                f"wrong support: pass {a.pass_id} at {a.location} ({scour['support']} is scoured)"
            )
    if scour is not None:
        due = range(scour["from_pass"], scour["from_pass"] + LOCATE_WITHIN_PASSES)
        if not any(a.pass_id in due and a.supports == [scour["support"]] for a in alerts):
            problems.append(
                f"{scour['depth_m']:g} m at {scour['support']} from pass {scour['from_pass']}: "
                f"not located within {LOCATE_WITHIN_PASSES} passes"
            )
    if restarts < crashes:
        problems.append(f"{crashes} injected crashes, {restarts} restarts")
    problems += [f"node failed: {n}" for n in failed]
    for topic, n in sorted(published.items()):
        if (
            topic != "/diagnostics"
            and topic not in contract.unrecorded_topics()
            and recorded.get(topic, 0) != n
        ):
            problems.append(f"{topic}: {n} published, {recorded.get(topic, 0)} in the bag")
    return problems


SOAK_PARAMS = (
    "scour_sim:\n  ros__parameters:\n    realtime_factor: 10.0\n"
    "scour_locator:\n  ros__parameters:\n    window_s: 6.0\n    offline_after_s: 3.0\n"
)
"""The soak's node parameters: a brisk pace, short windows, a quick offline verdict."""


@dataclass
class SoakReport:
    seed: int
    passes: int
    faults: list[dict[str, Any]]
    alerts: list[Alert]
    restarts: list[dict[str, Any]]
    windows_not_used: list[int]
    messages_in_bag: int
    problems: list[str]
    """What the soak got wrong; [] = passed."""
    wall_s: float
    scour: dict[str, Any] | None = None
    """The scour event of a scour soak (None: a healthy soak)."""
    bag_complete: bool = True
    """Every message each node life published is in the bag."""

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["alerts"] = [a.to_json() for a in self.alerts]
        d["wall_s"] = round(self.wall_s, 1)
        return d


def prepare_soak(
    passes: int, seed: int, out: Path, scour: dict[str, Any] | None = None
) -> tuple[Path, Path, dict[str, Any]]:
    """Write the soak's scenario and params into ``out`` (must be empty or new); their paths and
    the scenario document. ValueError for a bad request."""
    doc = soak_scenario(passes, seed, scour=scour)
    if out.exists() and any(out.iterdir()):
        raise ValueError(f"--out {out}: exists and is not empty")
    out.mkdir(parents=True, exist_ok=True)
    scenario_path = out / "scenario.yaml"
    scenario_path.write_text(yaml.safe_dump(doc, sort_keys=False))
    params = out / "params.yaml"
    params.write_text(SOAK_PARAMS)
    return scenario_path, params, doc


def run_soak(
    passes: int,
    seed: int,
    out: Path,
    domain_id: int,
    on_event: Callable[[str], None] | None = None,
    scour: dict[str, Any] | None = None,
) -> SoakReport:
    """One seeded soak through the whole graph, recorded and checked; ``out/soak.json`` holds it."""
    scenario_path, params, doc = prepare_soak(passes, seed, out, scour)
    crashes = sum(f["kind"] == "crash" for f in doc["faults"])
    options = RunOptions(scenario_path, params, domain_id, out / "logs", out / "stats", bag=out / "bag")
    result = run_graph(options, on_event=on_event)
    recorded = {t.name: t.count for t in bag_info(out / "bag").topics}
    published = published_totals(result.stats)
    problems = verdict(
        result.alerts, crashes, len(result.restarts), result.failed, published, recorded, scour
    )
    if result.recording_error:
        problems.append(f"recording stopped: {result.recording_error}")
    if len(result.windows) < len(doc["passes"]):
        problems.append(f"{len(result.windows)}/{len(doc['passes'])} passes processed")
    report = SoakReport(
        seed=seed,
        passes=len(doc["passes"]),
        faults=doc["faults"],
        alerts=result.alerts,
        restarts=result.restarts,
        windows_not_used=sorted(p for p, w in result.windows.items() if not w["ok"]),
        messages_in_bag=sum(recorded.values()),
        problems=problems,
        wall_s=result.wall_s,
        scour=scour,
        bag_complete=not any("in the bag" in p for p in problems),
    )
    (out / "soak.json").write_text(json.dumps(report.to_json(), indent=1))
    return report


def parse_seeds(text: str) -> list[int]:
    """``"1-50"``, ``"3,7,23"`` or ``"1-5,23"`` → the seeds, in order, each once."""
    seeds: list[int] = []
    for part in text.split(","):
        lo, sep, hi = part.strip().partition("-")
        try:
            a, b = int(lo), int(hi) if sep else int(lo)
        except ValueError:
            raise ValueError(f"--seeds {text!r}: expected A-B or a comma list of seeds, e.g. 1-50") from None
        if a < 0 or b < a:
            raise ValueError(f"--seeds {text!r}: {part!r} is not a range of seeds ≥ 0")
        seeds += [s for s in range(a, b + 1) if s not in seeds]
    return seeds


def _sweep_one(args: tuple[int, int, Path, int, bool]) -> SoakReport:
    seed, passes, out, domain_id, with_scour = args
    scour = scour_event(passes, seed) if with_scour else None
    return run_soak(passes, seed, out / f"seed_{seed:03d}", domain_id, scour=scour)


def soak_sweep(
    seeds: list[int],
    passes: int,
    out: Path,
    workers: int = 1,
    with_scour: bool = False,
    first_domain: int = 50,
    progress: Callable[[SoakReport], None] | None = None,
) -> list[SoakReport]:
    """Many seeded soaks (each a whole graph in its own domain) on a pool of worker processes, as
    the study runs its passes; ``out/summary.json`` and ``out/summary.md`` hold the table."""
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(s, passes, out, first_domain + k % 40, with_scour) for k, s in enumerate(seeds)]
    reports: dict[int, SoakReport] = {}
    for report in parallel.imap(_sweep_one, jobs, workers, isolate=True):
        reports[report.seed] = report
        if progress is not None:
            progress(report)
    ordered = [reports[s] for s in seeds]
    write_sweep_summary(ordered, out)
    return ordered


def write_sweep_summary(reports: list[SoakReport], out: Path) -> None:
    """Per seed: faults by kind, restarts, windows not used, false alarms, location, bag complete."""
    rows: list[dict[str, Any]] = []
    for rep in reports:
        by_kind: dict[str, int] = {}
        for fault in rep.faults:
            by_kind[fault["kind"]] = by_kind.get(fault["kind"], 0) + 1
        false_alarms = [p for p in rep.problems if p.startswith(("false alarm", "wrong support"))]
        rows.append({
            "seed": rep.seed,
            "faults": by_kind,
            "restarts": len(rep.restarts),
            "windows_not_used": len(rep.windows_not_used),
            "false_alarms": len(false_alarms),
            "scour": rep.scour,
            "located": None if rep.scour is None else not any("not located" in p for p in rep.problems),
            "bag_complete": rep.bag_complete,
            "problems": rep.problems,
            "wall_s": round(rep.wall_s, 1),
        })  # fmt: skip
    (out / "summary.json").write_text(json.dumps(rows, indent=1))
    scoured = [row for row in rows if row["scour"] is not None]
    lines = [
        "# scourwatch soak sweep",
        "",
        f"{len(rows)} seeded soaks of {reports[0].passes if reports else 0} passes each "
        f"(`scourwatch soak --seeds …`{' --scour' if scoured else ''}); generated "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.",
        "",
        f"- false alarms: {sum(r['false_alarms'] for r in rows)} in {len(rows)} soaks",
        f"- crashes restarted: {sum(r['restarts'] for r in rows)} restarts for "
        f"{sum(r['faults'].get('crash', 0) for r in rows)} injected crashes",
        f"- bags complete: {sum(r['bag_complete'] for r in rows)}/{len(rows)}",
    ]
    if scoured:
        ok = sum(bool(r["located"]) for r in scoured)
        lines.append(f"- scour located within {LOCATE_WITHIN_PASSES} passes: {ok}/{len(scoured)}")
    lines += [
        f"- soaks passed: {sum(not r['problems'] for r in rows)}/{len(rows)}",
        "",
        "| seed | faults by kind | restarts | windows not used | false alarms | scour | located | bag "
        "| wall s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        kinds = ", ".join(f"{k} {n}" for k, n in sorted(r["faults"].items())) or "–"
        sc = (
            "–"
            if r["scour"] is None
            else f"{r['scour']['support']} {r['scour']['depth_m']:g} m @ {r['scour']['from_pass']}"
        )
        located = "–" if r["located"] is None else ("yes" if r["located"] else "**no**")
        lines.append(
            f"| {r['seed']} | {kinds} | {r['restarts']} | {r['windows_not_used']} | {r['false_alarms']} "
            f"| {sc} | {located} | {'complete' if r['bag_complete'] else '**incomplete**'} | {r['wall_s']} |"
        )
    problems = [(r["seed"], p) for r in rows for p in r["problems"]]
    if problems:
        lines += ["", "## Problems", "", *(f"- seed {s}: {p}" for s, p in problems)]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
