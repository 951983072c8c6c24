"""The pier stream of ``tests/graph/test_traffic_graph.py`` on seeds that did not set its bounds:
each seed's two hours through the whole graph (``scourwatch run``), then the figures the test
bounds, per seed and over all — the distribution a bound is derived from.

    python -m tools.traffic_bounds --seeds 2941 2942 2943 2944 --out out/traffic_bounds

Each seed replaces both the scenario's ``seed`` (noise) and its ``traffic.seed`` (the stream). About
6 min a seed on 2 cores. Seeds go in the ledger as ``test`` (``docs/seeds.json``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "traffic_pier.yaml"


def figures(
    alerts: list[dict[str, Any]], scour_s: float, depth_m: float, support: str = "pier"
) -> dict[str, Any]:
    """What the test bounds: alerts naming another support or coming before the scour, the first
    naming alert's delay and depth error, the median depth error and the share within 0.5 m."""
    named = sorted((a for a in alerts if a["supports"]), key=lambda a: a["stamp"])
    depths = np.array([a["depths_m"][support] for a in named if support in a["depths_m"]])
    out: dict[str, Any] = {
        "alerts": len(alerts),
        "naming": len(named),
        "naming_another_support": sum(a["supports"] not in ([support], []) for a in alerts),
        "before_the_scour": sum(a["stamp"] <= scour_s for a in alerts),
    }
    if depths.size:
        out |= {
            "first_delay_s": named[0]["stamp"] - scour_s,
            "first_depth_error_m": float(depths[0] - depth_m),
            "median_depth_error_m": float(np.median(depths) - depth_m),
            "share_within_0_5_m": float(np.mean(np.abs(depths - depth_m) <= 0.5)),
        }
    return out


def run_seed(seed: int, out: Path) -> dict[str, Any]:
    """One seed's two hours through the graph; its figures (or why it failed)."""
    data = yaml.safe_load(SCENARIO.read_text())
    data["seed"] = data["traffic"]["seed"] = seed
    scenario, alerts = out / f"pier_{seed}.yaml", out / f"alerts_{seed}.json"
    scenario.write_text(yaml.safe_dump(data, sort_keys=False))
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": str(60 + seed % 30)}
    cmd = [sys.executable, "-m", "scourwatch", "run", "--scenario", str(scenario),
           "--alerts-json", str(alerts), "--log-dir", str(out / f"logs_{seed}")]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)
    if r.returncode != 0 or not alerts.exists():
        return {"seed": seed, "error": f"exit {r.returncode}: {(r.stderr or r.stdout).strip()[-300:]}"}
    (event,) = data["scour_schedule"]
    got = figures(json.loads(alerts.read_text()), float(event["at_s"]), float(event["scour"]["pier"]))
    return {"seed": seed, **got}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tools.traffic_bounds", description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, nargs="+", required=True)
    p.add_argument("--out", type=Path, default=ROOT / "out" / "traffic_bounds")
    args = p.parse_args(argv)
    from scourwatch.studies import provenance

    args.out.mkdir(parents=True, exist_ok=True)
    provenance.record(args.seeds, "test", "tools.traffic_bounds (test_traffic_graph's pier stream bounds)")
    rows = []
    for seed in args.seeds:
        rows.append(run_seed(seed, args.out))
        print(json.dumps(rows[-1]), flush=True)
    (args.out / "figures.json").write_text(json.dumps(rows, indent=1))
    return 0 if all("error" not in r for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
