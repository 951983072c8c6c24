"""``modes`` and ``simulate``: the bridge model and one vehicle pass, without ROS."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from bridge_model.config import ScourState
from scourwatch.cli.common import UsageError, load_bridge_config
from scourwatch.studies.progress import progress

CONFIG_HELP = "bridge model YAML: any key of bridge_model.config, SI units (default: the paper's bridge)"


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

    config = load_bridge_config(args.config)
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

    config = load_bridge_config(args.config)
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


def add_modes(sub: Any) -> None:
    p = sub.add_parser("modes", help="eigen analysis: the paper's Table 4, or one scour state")
    p.add_argument(
        "--scour",
        action="append",
        metavar="SUPPORT=DEPTH",
        help="scour depth in metres at lhs, pier, rhs or all (repeatable), e.g. --scour pier=2",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object for the scour state")
    p.add_argument("--plot", metavar="DIR", help="write mode-shape and frequency-change PNGs to DIR")
    p.add_argument("--config", metavar="FILE", help=CONFIG_HELP)
    p.set_defaults(func=cmd_modes)


def add_simulate(sub: Any) -> None:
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
    p.add_argument("--config", metavar="FILE", help=CONFIG_HELP)
    p.set_defaults(func=cmd_simulate)
