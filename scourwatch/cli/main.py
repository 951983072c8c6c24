"""The parser and ``main``: every command group adds its subcommands; user errors are caught here
once (one line, exit 2)."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence

from bridge_model.errors import UserError
from scourwatch.cli.bag import add_bag, add_plot
from scourwatch.cli.common import EXIT_USAGE, Parser
from scourwatch.cli.design import add_design
from scourwatch.cli.graph import add_locate, add_run, add_soak
from scourwatch.cli.keys import add_keys
from scourwatch.cli.model import add_modes, add_simulate
from scourwatch.cli.recordings import add_import
from scourwatch.cli.ros_tools import add_ros_tools
from scourwatch.cli.studies import add_campaign, add_campaigns, add_study, add_traffic


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="scourwatch", description="Locate bridge scour from vehicle-induced vibration.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    add_modes(sub)
    add_design(sub)
    add_simulate(sub)
    add_run(sub)
    add_locate(sub)
    add_soak(sub)
    add_bag(sub)
    add_study(sub)
    add_campaign(sub)
    add_campaigns(sub)
    add_traffic(sub)
    add_plot(sub)
    add_import(sub)
    add_ros_tools(sub)
    add_keys(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    Parser.argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(argv)
        func: Callable[[argparse.Namespace], int] = args.func
        return func(args)
    except UserError as exc:  # every package's user error, caught here once: one line, exit 2
        print(f"{getattr(exc, 'prog', 'scourwatch')}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("scourwatch: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `scourwatch … | head`: the reader has what it wanted
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
