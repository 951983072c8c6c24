"""The user's door: ``scourwatch <subcommand>``, one module per command group (``add(sub)``
registers its subcommands, each running a ``cmd_*``); bad input gives one line on stderr and exit
status 2, never a traceback."""

from scourwatch.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
