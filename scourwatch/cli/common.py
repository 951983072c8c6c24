"""What every command shares: the one-line usage error (exit 2), the parser that names an unknown
flag, domain ids, the seed ledger line."""

from __future__ import annotations

import argparse
import difflib
import os
import shlex
import sys
from collections.abc import Callable
from typing import ClassVar, NoReturn

from bridge_model.config import BridgeConfig
from bridge_model.errors import UserError

EXIT_USAGE = 2


class UsageError(UserError):
    """Raised for bad command-line input; reported as one line, exit status 2."""

    def __init__(self, message: str, prog: str = "scourwatch") -> None:
        super().__init__(message)
        self.prog = prog


class Parser(argparse.ArgumentParser):
    argv: ClassVar[list[str]] = []
    """The command line being parsed (set by ``main``): an unknown flag is named before a missing one."""

    def error(self, message: str) -> NoReturn:
        known = [s for s in self._option_string_actions if s.startswith("--")]
        for tok in Parser.argv:
            flag = tok.split("=", 1)[0]
            if flag.startswith("--") and flag not in known and self._subparsers is None:
                near = difflib.get_close_matches(flag, known, n=1)
                hint = f" (did you mean {near[0]}?)" if near else ""
                raise UsageError(f"unrecognized argument {flag}{hint}", self.prog)
        raise UsageError(message, self.prog)


def load_bridge_config(path: str | None) -> BridgeConfig:
    return BridgeConfig.from_yaml(path) if path else BridgeConfig()


def check_domain(domain_id: int) -> None:
    if not 0 <= domain_id <= 101:
        raise UsageError(f"--domain-id {domain_id}: must be 0–101")


def domain_of(args: argparse.Namespace, fallback: int) -> int:
    """``--domain-id``, else ``ROS_DOMAIN_ID`` from the environment, else ``fallback``; checked."""
    if args.domain_id is None:
        raw = os.environ.get("ROS_DOMAIN_ID", "").strip()
        if raw:
            try:
                args.domain_id = int(raw)
            except ValueError:
                raise UsageError(f"ROS_DOMAIN_ID={raw!r}: not an integer") from None
            if not 0 <= args.domain_id <= 101:
                raise UsageError(f"ROS_DOMAIN_ID={raw}: must be 0–101")
        else:
            args.domain_id = fallback
    check_domain(args.domain_id)
    return int(args.domain_id)


def event_printer(command: str) -> Callable[[str], None]:
    def on_event(text: str) -> None:
        print(f"scourwatch {command}: {text}", file=sys.stderr, flush=True)

    return on_event


def ledger_line(args: argparse.Namespace, seeds: list[int], tool: str) -> str:
    """The report's seed sentence from the ledger as it stood, then this run added to it."""

    from scourwatch.studies import provenance

    line = provenance.freshness(seeds)
    provenance.record(seeds, args.seed_role, f"{tool} {shlex.join(sys.argv[2:])}".strip())
    return line
