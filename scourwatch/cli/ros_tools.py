"""``echo``, ``topics``, ``env`` and ``layout``: looking at a running graph from your own shell."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from scourwatch.cli.common import UsageError, domain_of


def cmd_echo(args: argparse.Namespace) -> int:
    """Print a contract topic's messages as YAML (its QoS: a late subscriber gets latched alerts)."""
    from scourwatch.live.echo import contract_topic, echo

    try:
        contract_topic(args.topic)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.count is not None and args.count < 1:
        raise UsageError(f"--count {args.count}: must be ≥ 1")
    if args.timeout is not None and not args.timeout > 0:
        raise UsageError(f"--timeout {args.timeout}: must be > 0")
    from msgs_schema.signing import load_trusted
    from scourwatch.security.placement import trusted_signers_file

    try:
        trusted = load_trusted(trusted_signers_file(args.trust))
    except ValueError as exc:
        raise UsageError(f"--trust: {exc}") from None
    got = echo(
        args.topic, domain_of(args, 42), args.count, args.timeout, arrays=not args.no_arr,
        out=lambda text: print(text, flush=True), trusted=trusted,
    )  # fmt: skip
    if args.count is not None and got < args.count:
        print(
            f"scourwatch echo: {got}/{args.count} message(s) on {args.topic} before the timeout",
            file=sys.stderr,
        )
        return 1
    return 0


def cmd_topics(args: argparse.Namespace) -> int:
    """Topics on the domain: types, publishers, subscribers, rates heard (like ros2 topic list -v)."""
    from scourwatch.live.echo import topics

    if not args.listen > 0:
        raise UsageError(f"--listen {args.listen}: must be > 0")
    found = topics(domain_of(args, 42), args.listen)
    if not found:
        print(f"no topics heard on domain {domain_of(args, 42)} in {args.listen:g} s", file=sys.stderr)
        return 1
    width = max(len(t.name) for t in found)
    for t in found:
        rate = "" if t.rate_hz != t.rate_hz else f"{t.rate_hz:8.1f} Hz"
        print(f"{t.name:<{width}}  {', '.join(t.types):<40} {t.publishers} pub {t.subscribers} sub {rate}")
    return 0


def cmd_env(args: argparse.Namespace) -> int:
    """The exports that keep a user's own rclpy process on this host, as the graph's nodes are."""
    from scourwatch.graph.nodes import export_lines, shell_exports

    if args.secure:
        from scourwatch.security.placement import joiner_env

        if not args.plan:
            raise UsageError(
                "--secure needs --plan LOG_DIR/tls/plan.json (written by scourwatch run --secure)"
            )
        d = Path(args.secure)
        host_dir = d / "hosts" / (args.as_host or "hub") if (d / "hosts").is_dir() else d
        try:
            exports = joiner_env(host_dir, Path(args.plan), args.port)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        print('# eval "$(scourwatch env --secure …)": your own rclpy process then joins the run over TLS')
        print("\n".join(export_lines({"ROS_DOMAIN_ID": str(domain_of(args, 42)), **exports})))
        return 0
    print('# eval "$(scourwatch env)": your own rclpy process then stays on loopback, on this domain.')
    print("# Loopback is the Fast DDS profile's doing (every socket bound to 127.0.0.1); the rmw's own")
    print("# range is left at SYSTEM_DEFAULT because its LOCALHOST mode still binds 0.0.0.0.")
    print("\n".join(shell_exports(domain_of(args, 42))))
    return 0


def cmd_layout(args: argparse.Namespace) -> int:
    """Write (or print) the Foxglove layout of a bridge's live view."""
    from scourwatch.live.layout import layout_text, plan_of, write_layout

    try:
        plan = plan_of(args.bridge)
    except ValueError as exc:
        raise UsageError(f"layout: {exc}") from None
    if args.out is None:
        print(layout_text(plan), end="")
        return 0
    try:
        write_layout(plan, Path(args.out))
    except OSError as exc:
        raise UsageError(f"--out {args.out}: cannot write: {exc.strerror}") from None
    print(f"wrote {args.out}: in Foxglove, Import layout", file=sys.stderr)
    return 0


def add_ros_tools(sub: Any) -> None:
    p = sub.add_parser(
        "echo", help="print a topic's messages as YAML (the contract's QoS), like ros2 topic echo"
    )
    p.add_argument("topic", help="a topic of the contract, e.g. /scour/alerts")
    p.add_argument(
        "--count", type=int, metavar="N", help="exit after N messages (exit 1 if fewer by --timeout)"
    )
    p.add_argument("--timeout", type=float, metavar="S", help="give up after S seconds")
    p.add_argument("--no-arr", action="store_true", help="print arrays as their length (sample blocks)")
    p.add_argument(
        "--trust", metavar="FILE|DIR",
        help="verify alerts against these signers (alert_signers.json, or a host directory holding it;"
        " default: this machine's local signer, the one `scourwatch run` signs with)",
    )  # fmt: skip
    p.add_argument("--domain-id", type=int, help="DDS domain (default: $ROS_DOMAIN_ID, else 42)")
    p.set_defaults(func=cmd_echo)
    p = sub.add_parser("topics", help="topics on the domain: types, publishers, subscribers, rates")
    p.add_argument("--listen", type=float, default=3.0, metavar="S", help="listen this long (default 3 s)")
    p.add_argument("--domain-id", type=int, help="DDS domain (default: $ROS_DOMAIN_ID, else 42)")
    p.set_defaults(func=cmd_topics)
    p = sub.add_parser("env", help="the exports that keep your own rclpy process on loopback")
    p.add_argument("--domain-id", type=int, help="DDS domain (default: $ROS_DOMAIN_ID, else 42)")
    p.add_argument("--secure", metavar="KEYDIR", help="join a --secure run over TLS as a host of KEYDIR")
    p.add_argument("--as", dest="as_host", metavar="HOST", help="--secure: the host you are (default hub)")
    p.add_argument("--plan", metavar="PLAN", help="--secure: the run's LOG_DIR/tls/plan.json")
    p.add_argument(
        "--port", type=int, metavar="N", help="--secure: your TCP port (default: after the plan's)"
    )
    p.set_defaults(func=cmd_env)
    p = sub.add_parser(
        "layout", help="the Foxglove layout of a bridge's live view (its sensors and local modes)"
    )
    p.add_argument("--bridge", metavar="FILE", help="a bridge file with sensors (default: the paper's)")
    p.add_argument("--out", "-o", metavar="FILE", help="write it here (default: print it)")
    p.set_defaults(func=cmd_layout)
