"""A seeded fault soak: a healthy bridge, randomised traffic, and random sensor faults on every pass.

``soak_scenario`` draws the scenario (passes and faults) from one seed, so a soak that found a bug
replays exactly. The first ``baseline`` passes are clean (the locator learns from them); every
later pass gets up to two faults on random sensors, at most ``max_crashes`` of them crashes (each
on a different sensor, within the launcher's restart budget).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from msgs_schema.records import Alert
from sensor_nodes.faults import KINDS

SENSORS = ("S1", "S2", "S3", "S4")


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
