"""How the locator does on a bridge of your own, in the pure cores (no ROS): a baseline of healthy
passes, then passes with scour at each support in turn, each decided as the locator node would.

    python -m tools.bridge_trial --bridge bridges/three_span_instrumented.yaml --noise-density 1 \\
        --seed 2802 --json docs/bridges/three_span_trial.json

A developer's probe of the any-bridge locator (``locator_node.bridge_plan``), not the study: one
bridge as designed (no randomised soil), VBI passes at random speeds on roads A–B, each sensor an
accelerometer of the given noise density. It counts, per scour case, the windows located at the
scoured support, those naming a support that was not scoured (the worst failure), those whose
location was undetermined, and the depth error of the located ones.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from scour_sim_node.config import DIRECTIONS


@dataclass
class CaseTally:
    case: dict[str, float]
    windows: int = 0
    alarmed: int = 0
    located: int = 0
    """Named exactly the scoured supports."""
    wrong: int = 0
    """Named a support that was not scoured."""
    undetermined: int = 0
    depth_errors_m: list[float] = field(default_factory=list)

    def count(self, result: Any) -> None:
        """One window's decision against the case's truth."""
        self.windows += 1
        self.alarmed += bool(result.alarm)
        scoured = {s for s, d in self.case.items() if d > 0}
        if result.supports:
            if set(result.supports) - scoured:
                self.wrong += 1
            elif set(result.supports) == scoured:
                self.located += 1
                self.depth_errors_m += [result.depths_m[s] - self.case[s] for s in scoured]
        elif result.candidates:
            self.undetermined += 1

    def to_json(self) -> dict[str, Any]:
        err = self.depth_errors_m
        return {
            "scour": self.case,
            "windows": self.windows,
            "alarmed": self.alarmed,
            "located": self.located,
            "wrong_support": self.wrong,
            "undetermined": self.undetermined,
            "depth_rmse_m": math.sqrt(float(np.mean(np.square(err)))) if err else None,
        }


def parse_case(text: str) -> dict[str, float]:
    """``none``, or ``p2=1.5`` / ``west=1+east=1`` (support=depth, m, joined by +)."""
    if text == "none":
        return {}
    out = {}
    for item in text.split("+"):
        name, _, depth = item.partition("=")
        out[name.strip()] = float(depth)
    return out


class _Trial:
    """One bridge's locator fed VBI passes as the locator node would be, with per-direction tallies
    of the windows that identified each local mode (a mode rings only near the exit)."""

    def __init__(
        self, bridge_file: Path, noise_ug: float, baseline: int, seed: int, directions: tuple[str, ...]
    ) -> None:
        from bridge_model.bridge_file import load_bridge
        from bridge_model.fem.bridge import layout_of
        from locator_node.bridge_plan import plan_for
        from locator_node.locate import Locator, LocatorConfig
        from scour_sim_node.config import SimulationConfig

        self.config = load_bridge(bridge_file)
        self.layout = layout_of(self.config)
        plan = plan_for(self.config)
        self.locator = Locator(plan.reference_hz(), LocatorConfig(baseline_passes=baseline), bridge=plan)
        self.sim = SimulationConfig(sensors=self.layout.sensors)
        self.names = [s.name for s in self.layout.sensors]
        self.noise_ug = noise_ug
        self.rng = np.random.default_rng(seed)
        self.directions = directions
        local = [m for m in self.locator.plan if m.support is not None]
        self.seen = {d: {m.mode: 0 for m in local} for d in directions}
        self.passes = dict.fromkeys(directions, 0)

    def decide(self, pass_seed: int, scour: dict[str, float]) -> Any:
        """Simulate one pass (random speed, road A–B, direction) and decide its window."""
        from bridge_model.config import SupportDepths
        from scour_sim_node.config import PassSpec
        from scour_sim_node.vbi import Pass
        from sensor_nodes.offline import sensor_windows
        from sensor_nodes.physics import SensorSpec

        rng, directions = self.rng, self.directions
        spec = PassSpec(
            speed_kmh=float(rng.uniform(30.0, 100.0)), road_class=str(rng.choice(["A", "B"])),
            seed=pass_seed, scour=SupportDepths(scour),
            direction=str(rng.choice(directions)) if len(directions) > 1 else directions[0],
        )  # fmt: skip
        accel = Pass(spec, self.config, self.sim).run().accel
        fs = 1.0 / self.sim.dt
        specs = {s: SensorSpec(self.noise_ug) for s in self.names}
        sensed = sensor_windows(accel, self.names, None, pass_seed, fs, None, specs)
        windows = {s: w.window for s, w in sensed.items() if w.window is not None}
        result = self.locator.process(windows, fs)
        self.passes[spec.direction] += 1
        for m, est in zip(self.locator.plan, result.estimates, strict=True):
            if m.support is not None and est.valid:
                self.seen[spec.direction][m.mode] += 1
        return result


def run_trial(
    bridge_file: Path,
    noise_ug: float,
    baseline: int,
    per_case: int,
    cases: list[dict[str, float]],
    seed: int,
    directions: tuple[str, ...] = ("left_to_right",),
) -> dict[str, Any]:
    from threadpoolctl import threadpool_limits

    from scourwatch.studies.provenance import code_version

    threadpool_limits(1)
    trial = _Trial(bridge_file, noise_ug, baseline, seed, directions)
    t0 = time.perf_counter()
    for k in range(baseline):
        trial.decide(seed * 1000 + k, {})
    tallies = []
    for c, case in enumerate(cases):
        tally = CaseTally(case)
        for k in range(per_case):
            trial.locator.reset_persistence()
            tally.count(trial.decide(seed * 1000 + 100 * (c + 1) + k, case))
        tallies.append(tally)
        print(f"{case or 'healthy'}: {tally.to_json()}", file=sys.stderr, flush=True)
    locator = trial.locator
    return {
        "bridge": trial.layout.name,
        "bridge_file": str(bridge_file),
        "noise_density_ug_per_sqrt_hz": noise_ug,
        "baseline_passes": baseline,
        "passes_per_case": per_case,
        "seed": seed,
        "directions": list(directions),
        "model_update": locator.update.summary() if locator.update else None,
        "learnt_hz": locator.learnt_hz,
        "cases": [t.to_json() for t in tallies],
        "identified": {d: {"windows": trial.passes[d], "local_modes": trial.seen[d]} for d in directions},
        "wall_s": time.perf_counter() - t0,
        "commit": code_version(),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tools.bridge_trial", description=__doc__.split("\n\n")[0])
    p.add_argument("--bridge", required=True, type=Path, help="a bridge file with sensors")
    p.add_argument("--noise-density", type=float, default=1.0, help="µg/√Hz (default 1)")
    p.add_argument("--baseline", type=int, default=10, help="healthy passes learnt first (default 10)")
    p.add_argument("--passes", type=int, default=5, help="passes per scour case (default 5)")
    p.add_argument("--depth", type=float, default=1.0, help="m at each support in turn (default 1)")
    p.add_argument("--cases", help="instead: none,p2=1.5,west=1+east=1,…")
    p.add_argument(
        "--directions",
        default="left_to_right",
        help=f"the trucks' directions, one drawn at random per pass: {','.join(DIRECTIONS)}, or one of them"
        " (default left_to_right)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--seed-role", help="enter the seed in the ledger docs/seeds.json with this role")
    p.add_argument("--json", type=Path, help="write the result here")
    args = p.parse_args(argv)
    from bridge_model.bridge_file import load_bridge
    from bridge_model.fem.bridge import layout_of
    from locator_node.bridge_plan import plan_for

    try:
        config = load_bridge(args.bridge)
        plan_for(config)  # a bridge without sensors is refused here, in one line
        names = layout_of(config).names
        directions = tuple(args.directions.split(","))
        bad = sorted(set(directions) - set(DIRECTIONS))
        if bad or not directions:
            raise ValueError(f"--directions {args.directions}: choose among {', '.join(DIRECTIONS)}")
        cases = (
            [parse_case(c) for c in args.cases.split(",")]
            if args.cases
            else [{}, *({s: args.depth} for s in names)]
        )
    except (ValueError, OSError) as exc:
        print(f"bridge_trial: error: {exc}", file=sys.stderr)
        return 2
    if args.seed_role:
        from scourwatch.studies import provenance

        provenance.record([args.seed], args.seed_role, f"bridge_trial {args.bridge.name}")
    out = run_trial(args.bridge, args.noise_density, args.baseline, args.passes, cases, args.seed, directions)
    text = json.dumps(out, indent=1)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(text + "\n")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
