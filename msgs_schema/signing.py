"""Alerts signed by the locator's key (Ed25519), verified by whoever reads them.

A TLS link keeps a rogue host out; a signature also keeps out a forged alert from a host that is
in (a compromised process on the locator's own host with valid transport, a replayed bag edited
afterwards). The signature covers every field a reader acts on, in a fixed byte layout (not the
CDR, so a bag read by another library verifies the same), and the signer's name: a signature by
an untrusted name, a field changed, or none at all gives a verdict that is never "trusted".

Pure: works on any object with the ScourAlert attributes (an rclpy message, a decoded bag
message, a test's namespace).
"""

from __future__ import annotations

import base64
import json
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey, Ed25519PublicKey

DOMAIN_TAG = b"scourwatch/ScourAlert/v2\x00"
"""Prefixed to what is signed, so a signature over anything else never verifies as an alert (v2:
the runner-up, its odds and the candidates of an undetermined location joined the layout)."""


def pack_str(s: str) -> bytes:
    """A string as signed bytes: its UTF-8 length (uint32 LE), then the bytes."""
    b = s.encode()
    return struct.pack("<I", len(b)) + b


def _strs(xs: Any) -> bytes:
    xs = list(xs)
    return struct.pack("<I", len(xs)) + b"".join(pack_str(str(x)) for x in xs)


def _floats(xs: Any) -> bytes:
    xs = [float(x) for x in xs]
    return struct.pack(f"<I{len(xs)}d", len(xs), *xs)


def signed_bytes(msg: Any, signer: str) -> bytes:
    """The exact bytes a signature covers: the tag, the signer, then every field in message order."""
    stamp = msg.header.stamp
    parts = [
        DOMAIN_TAG,
        pack_str(signer),
        struct.pack("<iI", int(stamp.sec), int(stamp.nanosec)),
        pack_str(str(msg.header.frame_id)),
        struct.pack("<IB", int(msg.pass_id), int(msg.location)),
        _strs(msg.supports),
        _strs(msg.modes),
        _floats(msg.shifts_percent),
        _strs(msg.sensors_used),
        _floats([msg.confidence]),
        _strs(getattr(msg, "runner_up", [])),
        _floats([getattr(msg, "runner_up_log10_odds", 0.0)]),
        _strs(getattr(msg, "candidates", [])),
        pack_str(str(getattr(msg, "undetermined", ""))),
        _floats(msg.depths_m),
        _floats(msg.depth_sigma_m),
        _floats([msg.window_start_s, msg.window_end_s]),
        _strs(getattr(msg, "window_modes", [])),
        _floats(getattr(msg, "windows_per_hour", [])),
    ]
    return b"".join(parts)


def sign(msg: Any, key: Ed25519PrivateKey, signer: str) -> bytes:
    """The 64-byte signature of ``msg`` by ``signer`` (the caller puts both on the message)."""
    return key.sign(signed_bytes(msg, signer))


@dataclass(frozen=True)
class Verdict:
    trusted: bool
    signer: str
    reason: str
    """'signed by S' when trusted; otherwise why not (unsigned, unknown signer, bad signature)."""

    def label(self) -> str:
        return f"TRUSTED ({self.reason})" if self.trusted else f"UNTRUSTED: {self.reason} — not a scour alert"


def verify(msg: Any, signer: str, signature: bytes, trusted: dict[str, Ed25519PublicKey]) -> Verdict:
    """Whether ``signature`` by ``signer`` covers ``msg`` and ``signer`` is one of ``trusted``."""
    if not signature:
        return Verdict(False, signer, "unsigned")
    if signer not in trusted:
        return Verdict(False, signer, f"signed by {signer or 'nobody'!r}, not a trusted signer")
    if len(signature) != 64:
        return Verdict(False, signer, f"a signature of {len(signature)} bytes (Ed25519 has 64)")
    try:
        trusted[signer].verify(bytes(signature), signed_bytes(msg, signer))
    except InvalidSignature:
        return Verdict(False, signer, f"bad signature for {signer!r} (a field changed, or another key)")
    return Verdict(True, signer, f"signed by {signer}")


def new_key() -> Ed25519PrivateKey:
    return Ed25519PrivateKey.generate()


def public_b64(key: Ed25519PrivateKey | Ed25519PublicKey) -> str:
    pub = key.public_key() if isinstance(key, Ed25519PrivateKey) else key
    return base64.b64encode(
        pub.public_bytes(serialization.Encoding.Raw, serialization.PublicFormat.Raw)
    ).decode()


def load_private(path: Path | str) -> Ed25519PrivateKey:
    """A PEM Ed25519 private key (``scourwatch keys issue`` writes ``alert.key``, 0600)."""
    key = serialization.load_pem_private_key(Path(path).read_bytes(), password=None)
    if not isinstance(key, Ed25519PrivateKey):
        raise ValueError(f"{path}: not an Ed25519 private key")
    return key


def load_trusted(path: Path | str) -> dict[str, Ed25519PublicKey]:
    """The trusted signers, ``{"hub": "<base64 raw public key>", …}`` (``alert_signers.json``)."""
    try:
        raw = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: cannot read the trusted signers ({exc})") from None
    if not isinstance(raw, dict):
        raise ValueError(f"{path}: expected a mapping of signer name to public key")
    out = {}
    for name, b64 in raw.items():
        try:
            out[str(name)] = Ed25519PublicKey.from_public_bytes(base64.b64decode(b64, validate=True))
        except (ValueError, TypeError) as exc:
            raise ValueError(f"{path}: signer {name!r}: not an Ed25519 public key ({exc})") from None
    return out


def check(msg: Any, trusted: dict[str, Ed25519PublicKey]) -> Verdict:
    """The verdict on a ScourAlert by the signer and signature it carries (none: unsigned)."""
    return verify(msg, str(getattr(msg, "signer", "")), bytes(getattr(msg, "signature", b"")), trusted)
