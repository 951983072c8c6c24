"""The hold-then-judge gate of ``--secure``: a sensor's blocks are used only once its host identity
has been checked against the CA and CRL; until then they are held (at most ``HELD_BLOCKS``), and a
sensor that talks without an identity for ``NO_IDENTITY_S`` of data is refused.

Pure (no ROS): ``msgs_schema.identity.Trust`` checks the certificates; the node passes the
messages through and acts on each ``Verdict`` (use the released blocks, drop a refused sensor).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from msgs_schema import identity

__all__ = ["HELD_BLOCKS", "NO_IDENTITY_S", "TrustGate", "Verdict"]

HELD_BLOCKS = 400
"""Blocks of a sensor whose identity has not arrived yet, kept until it does (100 s at 4 blocks/s);
beyond, the oldest go."""
NO_IDENTITY_S = 10.0
"""A sensor whose blocks come without a host identity this long is refused."""


@dataclass
class Verdict:
    """What a judgement changed: blocks now usable, or a sensor refused (its unfinished data to
    drop), and the note to log."""

    sensor: str
    released: list[Any] = field(default_factory=list)
    refused: bool = False
    note: str = ""


class TrustGate:
    def __init__(self, trust: identity.Trust, sensors: tuple[str, ...] | list[str]) -> None:
        self.trust, self.sensors = trust, tuple(sensors)
        self.identities: dict[str, Any] = {}
        self.verified: set[str] = set()
        self.untrusted: dict[str, str] = {}
        """Sensor → why its host is refused (its blocks are not used; it is offline)."""
        self.held: dict[str, list[Any]] = {}
        """Blocks of a sensor whose identity has not yet been checked."""
        self.held_since: dict[str, float] = {}

    def admit(self, sensor: str, block: Any, now: float) -> bool:
        """True: use the block now; False: it is held until the sensor is judged (or dropped, the
        sensor being refused)."""
        if sensor in self.verified:
            return True
        if sensor not in self.untrusted:
            held = self.held.setdefault(sensor, [])
            self.held_since.setdefault(sensor, now)
            held.append(block)
            del held[:-HELD_BLOCKS]
        return False

    def on_identity(self, sensor: str, msg: Any) -> Verdict | None:
        """A host identity announced (None: it names no sensor of the bridge)."""
        if sensor not in self.sensors:
            return None
        self.identities[sensor] = msg
        return self.judge(sensor, self.trust.check(msg))

    def judge(self, s: str, why: str | None) -> Verdict:
        """Accept ``s``'s host (its held blocks are released) or refuse it (why: ``why``)."""
        if why is None:
            if s in self.verified:
                return Verdict(s)
            self.verified.add(s)
            note = ""
            if self.untrusted.pop(s, None) is not None:
                note = f"{s} trusted again (host {self.host(s)})"
            self.held_since.pop(s, None)
            return Verdict(s, released=self.held.pop(s, []), note=note)
        self.verified.discard(s)
        first = s not in self.untrusted
        self.untrusted[s] = why
        self.held.pop(s, None)
        self.held_since.pop(s, None)
        return Verdict(s, refused=True, note=f"untrusted: {why}" if first else "")

    def check(self, now: float, resumed: float) -> list[Verdict]:
        """A changed CRL re-judges every host; a sensor talking without an identity is refused
        (``resumed``: when the node last came out of a stall, from which silence counts)."""
        out = []
        if self.trust.refresh():
            out += [self.judge(s, self.trust.check(msg)) for s, msg in self.identities.items()]
        for s, t in list(self.held_since.items()):
            if s not in self.identities and now - max(t, resumed) > NO_IDENTITY_S:
                out.append(self.judge(s, f"no host identity announced in {NO_IDENTITY_S:g} s of data"))
        return out

    def host(self, s: str) -> str:
        return identity.host_of(self.identities[s].certificate_pem)

    def host_status(self, s: str) -> str:
        """A sensor's host as /diagnostics shows it."""
        if s in self.untrusted:
            return f"untrusted: {self.untrusted[s]}"
        return self.host(s) if s in self.verified else "no identity yet"
