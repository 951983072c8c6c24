"""A seeded fault soak: a healthy bridge, randomised traffic, and random sensor faults on every pass.

``soak_scenario`` draws the scenario (passes and faults) from one seed, so a soak that found a bug
replays exactly. The first ``baseline`` passes are clean (the locator learns from them); every
later pass gets up to two faults on random sensors, at most ``max_crashes`` of them crashes (each
on a different sensor, within the launcher's restart budget).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from bridge_model.names import SENSOR_NAMES
from msgs_schema.records import Alert
from scourwatch.bag.rosbag2 import info as bag_info
from scourwatch.launch import RunOptions, run_graph
from sensor_nodes.faults import KINDS

SENSORS = SENSOR_NAMES


def soak_scenario(passes: int = 20, seed: int = 0, baseline: int = 3, max_crashes: int = 2) -> dict[str, Any]:
    if passes <= baseline or baseline < 2:
        raise ValueError(f"passes = {passes}, baseline = {baseline}: need passes > baseline ≥ 2")
    rng = np.random.default_rng(seed)
    plan: list[dict[str, Any]] = [
        {"speed_kmh": round(float(rng.uniform(60, 100)), 1), "road_class": str(rng.choice(["A", "B"]))}
        for _ in range(passes)
    ]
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


def verdict(
    alerts: list[Alert],
    crashes: int,
    restarts: int,
    failed: list[str],
    published: dict[str, int],
    recorded: dict[str, int],
) -> list[str]:
    """What the soak got wrong ([] = passed): a false alarm (the bridge is healthy), a crash not
    restarted or a node failed, a message published but not in the bag. /diagnostics is left out:
    the recorder's own last status is published after it stopped recording."""
    problems = [f"false alarm: pass {a.pass_id} at {a.location}" for a in alerts]
    if restarts < crashes:
        problems.append(f"{crashes} injected crashes, {restarts} restarts")
    problems += [f"node failed: {n}" for n in failed]
    for topic, n in sorted(published.items()):
        if topic != "/diagnostics" and recorded.get(topic, 0) != n:
            problems.append(f"{topic}: {n} published, {recorded.get(topic, 0)} in the bag")
    return problems


SOAK_PARAMS = (
    "scour_sim:\n  ros__parameters:\n    realtime_factor: 10.0\n"
    "scour_locator:\n  ros__parameters:\n    window_s: 6.0\n    offline_after_s: 3.0\n"
)
"""The soak's node parameters: a brisk pace, short windows, a quick offline verdict."""


@dataclass
class SoakReport:
    passes: int
    faults: list[dict[str, Any]]
    alerts: list[Alert]
    restarts: list[dict[str, Any]]
    windows_not_used: list[int]
    messages_in_bag: int
    problems: list[str]
    """What the soak got wrong; [] = passed."""
    wall_s: float

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["alerts"] = [a.to_json() for a in self.alerts]
        d["wall_s"] = round(self.wall_s, 1)
        return d


def prepare_soak(passes: int, seed: int, out: Path) -> tuple[Path, Path, dict[str, Any]]:
    """Write the soak's scenario and params into ``out`` (must be empty or new); their paths and
    the scenario document. ValueError for a bad request."""
    doc = soak_scenario(passes, seed)
    if out.exists() and any(out.iterdir()):
        raise ValueError(f"--out {out}: exists and is not empty")
    out.mkdir(parents=True, exist_ok=True)
    scenario_path = out / "scenario.yaml"
    scenario_path.write_text(yaml.safe_dump(doc, sort_keys=False))
    params = out / "params.yaml"
    params.write_text(SOAK_PARAMS)
    return scenario_path, params, doc


def run_soak(
    passes: int, seed: int, out: Path, domain_id: int, on_event: Callable[[str], None] | None = None
) -> SoakReport:
    """One seeded soak through the whole graph, recorded and checked; ``out/soak.json`` holds it."""
    scenario_path, params, doc = prepare_soak(passes, seed, out)
    crashes = sum(f["kind"] == "crash" for f in doc["faults"])
    options = RunOptions(scenario_path, params, domain_id, out / "logs", out / "stats", bag=out / "bag")
    result = run_graph(options, on_event=on_event)
    recorded = {t.name: t.count for t in bag_info(out / "bag").topics}
    problems = verdict(
        result.alerts, crashes, len(result.restarts), result.failed, published_totals(result.stats), recorded
    )
    if result.recording_error:
        problems.append(f"recording stopped: {result.recording_error}")
    if len(result.windows) < len(doc["passes"]):
        problems.append(f"{len(result.windows)}/{len(doc['passes'])} passes processed")
    report = SoakReport(
        passes=len(doc["passes"]),
        faults=doc["faults"],
        alerts=result.alerts,
        restarts=result.restarts,
        windows_not_used=sorted(p for p, w in result.windows.items() if not w["ok"]),
        messages_in_bag=sum(recorded.values()),
        problems=problems,
        wall_s=result.wall_s,
    )
    (out / "soak.json").write_text(json.dumps(report.to_json(), indent=1))
    return report
