"""``design``: where a bridge's sensors go and the smallest scour each would show."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import yaml

from scourwatch.cli.common import UsageError


def cmd_design(args: argparse.Namespace) -> int:
    from bridge_model.bridge_file import PAPER_FILE, load_bridge
    from scourwatch.design.sensors import propose

    source = Path(args.bridge) if args.bridge else PAPER_FILE
    config = load_bridge(source)
    if not args.noise_density > 0:
        raise UsageError(f"--noise-density {args.noise_density:g}: must be a positive number of µg/√Hz")
    if args.windows_per_day < 1:
        raise UsageError(f"--windows-per-day {args.windows_per_day}: must be ≥ 1")
    print(f"design: {args.passes} healthy VBI passes of {source.name} …", file=sys.stderr)
    design = propose(config, args.noise_density, args.windows_per_day, passes=args.passes, seed=args.seed)
    if args.seed_role:
        from scourwatch.studies import provenance

        provenance.record([args.seed], args.seed_role, f"design {source.name}")
    if args.json:
        from scourwatch.studies.provenance import code_version

        out = {**design_json(design), "seed": args.seed, "passes": args.passes, "commit": code_version()}
        print(json.dumps(out, indent=1))
    else:
        print(design_text(design))
    if args.write:
        _write(source, Path(args.write), design)
        print(f"wrote {args.write}", file=sys.stderr)
    return 0


def design_json(design: Any) -> dict[str, Any]:
    return {
        "bridge": design.bridge,
        "noise_density_ug_per_sqrt_hz": design.noise_density_ug,
        "windows_per_day": design.windows_per_day,
        "z_star": design.z_star,
        "sensors": [
            {
                "name": p.sensor.name,
                "support": p.sensor.support,
                "height_m": p.sensor.height_m,
                "mode": p.mode,
                "frequency_hz": p.frequency_hz,
                "amplitude_m_s2": p.amplitude_m_s2,
                "sigma_hz": p.sigma_hz,
                "slope_hz_per_m": p.slope_hz_per_m,
                "slope_support": p.slope_support,
                "min_depth_window_m": p.min_depth_window_m,
                "min_depth_day_m": p.min_depth_day_m,
            }
            for p in design.placements
        ],
    }


def design_text(design: Any) -> str:
    lines = [
        f"{design.bridge}: sensors at {design.noise_density_ug:g} µg/√Hz, "
        f"{design.windows_per_day} windows a day (sensor-noise limit, z* {design.z_star:.2f})",
        f"{'sensor':<7} {'support':<10} {'height m':>8} {'mode':>6} {'Hz':>7} {'σ_f Hz':>9} "
        f"{'∂f/∂d Hz/m':>11} {'d_min window m':>15} {'d_min day m':>12}",
    ]
    for p in design.placements:
        lines.append(
            f"{p.sensor.name:<7} {p.sensor.support:<10} {p.sensor.height_m:8.1f} {p.mode:>6} "
            f"{p.frequency_hz:7.3f} {p.sigma_hz:9.2e} {p.slope_hz_per_m:11.4f} "
            f"{p.min_depth_window_m:15.2f} {p.min_depth_day_m:12.2f}"
        )
    return "\n".join(lines)


def _write(source: Path, out: Path, design: Any) -> None:
    """The bridge file with the proposed sensors (every other key as it was)."""
    data = yaml.safe_load(source.read_text())
    data["sensors"] = [
        {"name": p.sensor.name, "support": p.sensor.support, "height_m": float(p.sensor.height_m)}
        for p in design.placements
    ]
    how = f"scourwatch design --noise-density {design.noise_density_ug:g}"
    head = f"# {source.name} with the sensors `{how}` proposed\n"
    try:
        out.write_text(head + yaml.safe_dump(data, sort_keys=False, allow_unicode=True))
    except OSError as exc:
        raise UsageError(f"--write {out}: cannot write: {exc.strerror}") from None


def add_design(sub: Any) -> None:
    p = sub.add_parser("design", help="where to mount each support's sensor, and the scour it would show")
    p.add_argument(
        "--bridge", metavar="FILE", help="a bridge file (default: the paper's, bridges/paper.yaml)"
    )
    p.add_argument(
        "--noise-density", type=float, required=True, metavar="D", help="sensor noise density, µg/√Hz"
    )
    p.add_argument("--windows-per-day", type=int, default=96, metavar="W", help="windows a day (default 96)")
    p.add_argument("--passes", type=int, default=5, help="healthy VBI passes for the amplitudes (default 5)")
    p.add_argument("--seed", type=int, default=0, help="seed of those passes (default 0)")
    p.add_argument("--seed-role", help="enter the seed in the ledger docs/seeds.json with this role")
    p.add_argument("--json", action="store_true", help="print one JSON object (with the commit)")
    p.add_argument("--write", metavar="FILE", help="write the bridge file with the proposed sensors")
    p.set_defaults(func=cmd_design)
