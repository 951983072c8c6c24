"""The user's door: ``scourwatch <subcommand>``.

Bad input gives one line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

from scour_sim_node.config import BridgeConfig, ConfigError, ScourState

EXIT_USAGE = 2


class UsageError(Exception):
    """Raised for bad command-line input; reported as one line, exit status 2."""

    def __init__(self, message: str, prog: str = "scourwatch") -> None:
        super().__init__(message)
        self.prog = prog


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise UsageError(message, self.prog)


def _load_bridge_config(path: str | None) -> BridgeConfig:
    return BridgeConfig.from_yaml(path) if path else BridgeConfig()


def cmd_modes(args: argparse.Namespace) -> int:
    from scour_sim_node.fem.bridge import assemble
    from scour_sim_node.fem.modes import solve_modes, summarise
    from scour_sim_node.fem.postprocess import (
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


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="scourwatch", description="Locate bridge scour from vehicle-induced vibration.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        func: Callable[[argparse.Namespace], int] = args.func
        return func(args)
    except UsageError as exc:
        print(f"{exc.prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except ConfigError as exc:
        print(f"scourwatch: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("scourwatch: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
