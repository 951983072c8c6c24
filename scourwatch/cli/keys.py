"""``keys``: the network's CA, per-host keys and certificates, revocation."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from scourwatch.cli.common import EXIT_USAGE, Parser


def cmd_keys(args: argparse.Namespace) -> int:
    from scourwatch.security.keys import KeyDir, KeysError

    keys = KeyDir(args.dir)
    try:
        if args.keys_command == "init":
            cert = keys.init(args.name, args.days)
            print(
                f"CA {cert.subject.rfc4514_string()} in {keys.ca_dir} (its key 0600: keep it on this machine)"
            )
        elif args.keys_command == "issue":
            out = keys.issue(args.host, tuple(args.ip), args.days)
            print(f"{args.host}: key (0600) and certificate in {out}; copy that directory to {args.host}")
        elif args.keys_command == "revoke":
            row = keys.revoke(args.host)
            print(
                f"{args.host}: certificate {row.serial:x} revoked at {row.revoked_at}; "
                f"hand {keys.ca_dir / 'crl.pem'} to every host (copied into each host directory here)"
            )
        else:  # list
            for r in keys.index():
                state = f"revoked {r.revoked_at}" if r.revoked_at else f"valid to {r.not_after}"
                print(f"{r.host:24s} {r.serial:x}  {state}")
    except KeysError as exc:
        print(f"scourwatch keys: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    return 0


def add_keys(sub: Any) -> None:
    p = sub.add_parser("keys", help="the network's CA: per-host TLS keys and certificates, revocation")
    keys_sub = p.add_subparsers(dest="keys_command", required=True, parser_class=Parser)
    k = keys_sub.add_parser("init", help="make the CA in DIR (its key 0600, a certificate, an empty CRL)")
    k.add_argument("dir", type=Path, metavar="DIR")
    k.add_argument("--name", default="scourwatch network CA", help="the CA's common name")
    k.add_argument("--days", type=int, default=3650, help="the CA certificate's validity (default 3650)")
    k = keys_sub.add_parser("issue", help="a host's key and certificate, in DIR/hosts/HOST")
    k.add_argument("dir", type=Path, metavar="DIR")
    k.add_argument("host", metavar="HOST", help="the host's DNS name (the certificate's CN and SAN)")
    k.add_argument("--ip", action="append", default=[], metavar="ADDR", help="an IP address SAN (repeatable)")
    k.add_argument("--days", type=int, default=365, help="validity (default 365)")
    k = keys_sub.add_parser("revoke", help="revoke HOST's certificate: a new CRL for every host")
    k.add_argument("dir", type=Path, metavar="DIR")
    k.add_argument("host", metavar="HOST")
    k = keys_sub.add_parser("list", help="every certificate issued, in force or revoked")
    k.add_argument("dir", type=Path, metavar="DIR")
    p.set_defaults(func=cmd_keys)
