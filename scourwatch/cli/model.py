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

    if args.bridge:
        return _bridge_modes(args)
    config = load_bridge_config(args.config)
    scour = ScourState.parse(args.scour)
    scour.validate_for(config)
    custom = bool(args.scour)

    if args.json:
        print(json.dumps(_modes_json(config, scour.as_dict())))
    elif custom:
        t0 = time.perf_counter()
        model = assemble(config, scour)
        print(single_case_text(model, summarise(model), scour))
        print(f"(assembly + eigen solve: {time.perf_counter() - t0:.3f} s)")
    else:
        cases = solve_cases(config)
        print(table4_text(cases))

    if args.plot:
        out = _plot_dir(args.plot)
        model = assemble(config, scour)
        modes = solve_modes(model)
        written = [plot_mode_shapes(model, modes, summarise(model, modes), out / "mode_shapes.png")]
        written.append(plot_frequency_change(solve_cases(config), out / "frequency_change.png"))
        for p in written:
            print(f"wrote {p}", file=sys.stderr if args.json else sys.stdout)
    return 0


def _plot_dir(path: str) -> Path:
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--plot {out}: cannot create directory: {exc.strerror}") from None
    return out


def _modes_json(config: Any, depths: dict[str, float]) -> dict[str, Any]:
    """``modes --json``: DOF counts, the state, named modes and their dominant energy, the 12
    lowest frequencies, each support's local mode and the sensitivities (``support_modes``)."""
    from bridge_model.fem.bridge import layout_of
    from bridge_model.fem.support_modes import support_modes

    report = support_modes(config, depths)
    return {
        "bridge": layout_of(config).name,
        "dof_total": report.dof_total,
        "dof_active": report.dof_active,
        "scour": {n: float(depths.get(n, 0.0)) for n in layout_of(config).names},
        "modes": report.modes,
        "dominant": report.dominant,
        "frequencies_hz": report.frequencies_hz,
        "local": report.local,
        "sensitivity_percent_per_m": report.sensitivity_percent_per_m,
    }


def _bridge_modes(args: argparse.Namespace) -> int:
    """``modes --bridge FILE``: any bridge's modes, local modes and sensitivities."""
    from bridge_model.bridge_file import load_bridge
    from bridge_model.config import parse_depths
    from bridge_model.fem.bridge import layout_of

    if args.config:
        raise UsageError("--bridge and --config: give one (a bridge file describes the whole bridge)")
    if args.plot:
        raise UsageError("--plot: mode-shape plots are drawn for the paper's bridge only (omit --bridge)")
    config = load_bridge(args.bridge)
    layout = layout_of(config)
    depths = parse_depths(args.scour, layout.names)
    report = _modes_json(config, depths)  # assembling the state checks its depths
    if args.json:
        print(json.dumps(report))
        return 0
    print(f"{layout.name}: spans {' + '.join(f'{s:g}' for s in layout.spans_m)} m, "
          f"{report['dof_total']} DOFs ({report['dof_active']} active)")  # fmt: skip
    state = ", ".join(f"{n} {d:g} m" for n, d in report["scour"].items() if d) or "no scour"
    print(f"state: {state}")
    print("lowest frequencies, Hz: " + " ".join(f"{f:.3f}" for f in report["frequencies_hz"]))
    names = list(report["modes"])
    print(
        f"{'support':<22} {'local mode Hz':>13}  " + "  ".join(f"{m:>8}" for m in names) + "   (%/m of scour)"
    )
    for s in layout.supports:
        sens = report["sensitivity_percent_per_m"][s.name]
        cells = "  ".join(f"{sens[m]:8.3f}" for m in names)
        print(f"{s.title + ' (' + s.name + ')':<22} {report['local'][s.name]:13.3f}  {cells}")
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
        help="scour depth in metres at a support (lhs, pier, rhs on the paper's bridge, the file's names "
        "with --bridge) or all (repeatable), e.g. --scour pier=2",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object for the scour state")
    p.add_argument("--plot", metavar="DIR", help="write mode-shape and frequency-change PNGs to DIR")
    p.add_argument("--config", metavar="FILE", help=CONFIG_HELP)
    p.add_argument(
        "--bridge",
        metavar="FILE",
        help="a bridge file (keys: docs/bridges.md; e.g. bridges/three_span.yaml): any bridge's modes",
    )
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
