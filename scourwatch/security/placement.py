"""Which keys each node of a run uses (``scourwatch run [--secure KEYDIR]``).

Without ``--secure`` the graph stays on this host and its alerts are signed by this machine's own
local key (made on first use: ``local_signer``), so that ``echo``, the recorder and the launcher
can tell the locator's alerts from anything else published on the domain. With ``--secure
KEYDIR`` (a directory made by ``scourwatch keys``) each node runs as a host of that network
(``--on NODE=HOST``; the rest as ``--as HOST``): the locator signs with its host's alert key and
checks every sensor's host identity against the CA and CRL, the sensors announce theirs, the
recorder and the launcher verify alerts against the network's trusted signers.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from msgs_schema import signing

LOCAL_SIGNER = "local"


def local_keys_dir() -> Path:
    """This machine's local signing key: ``$SCOURWATCH_KEYS``, else the XDG data directory."""
    env = os.environ.get("SCOURWATCH_KEYS")
    if env:
        return Path(env)
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "scourwatch" / "local"


def local_signer() -> Path:
    """The local signer's directory (``alert.key`` 0600, ``alert_signers.json``), made if absent."""
    d = local_keys_dir()
    key_path, signers = d / "alert.key", d / "alert_signers.json"
    if not key_path.exists():
        from scourwatch.security.keys import write_private_key

        key = signing.new_key()
        tmp = d / "alert.key.tmp"
        tmp.unlink(missing_ok=True)  # a torn earlier attempt
        write_private_key(tmp, key)
        tmp.replace(key_path)
        signers.write_text(json.dumps({LOCAL_SIGNER: signing.public_b64(key)}, indent=1))
    elif not signers.exists():
        key = signing.load_private(key_path)
        signers.write_text(json.dumps({LOCAL_SIGNER: signing.public_b64(key)}, indent=1))
    return d


def trusted_signers_file(path: Path | str | None = None) -> Path:
    """An ``alert_signers.json``: ``path`` itself, or the one in directory ``path``; None:
    ``$SCOURWATCH_TRUST`` (``scourwatch env --secure`` exports it), else the local signer's."""
    if path is None and os.environ.get("SCOURWATCH_TRUST"):
        path = os.environ["SCOURWATCH_TRUST"]
    if path is None:
        return local_signer() / "alert_signers.json"
    p = Path(path)
    return p / "alert_signers.json" if p.is_dir() else p


@dataclass(frozen=True)
class Placement:
    """Where each node runs, as a host of the network in ``keydir`` (``--secure``)."""

    keydir: Path
    default_host: str = "hub"
    hosts: dict[str, str] = field(default_factory=dict)
    """Node name → host (``--on``); the others run as ``default_host``."""

    def host_of(self, node: str) -> str:
        return self.hosts.get(node, self.default_host)

    def host_dir(self, node: str) -> Path:
        return (self.keydir / "hosts" / self.host_of(node)).resolve()

    def check(self, nodes: list[str]) -> None:
        """Every host a node runs as has its directory (clear error naming what is missing)."""
        if not (self.keydir / "hosts").is_dir():
            raise ValueError(
                f"--secure {self.keydir}: not a key directory (make one: scourwatch keys init DIR;"
                " scourwatch keys issue DIR HOST)"
            )
        unknown = sorted(set(self.hosts) - set(nodes))
        if unknown:
            raise ValueError(f"--on: no node named {', '.join(unknown)} (nodes: {', '.join(nodes)})")
        for node in nodes:
            d = self.host_dir(node)
            for f in ("host.pem", "host.key", "alert.key", "ca.pem", "crl.pem", "alert_signers.json"):
                if not (d / f).exists():
                    raise ValueError(
                        f"--secure: {node} runs as host {self.host_of(node)!r}, but {d / f} is missing"
                        f" (scourwatch keys issue {self.keydir} {self.host_of(node)})"
                    )


def node_params(node: str, placement: Placement | None) -> dict[str, Any]:
    """The key parameters of one node of the graph (none for nodes that hold no keys)."""
    if placement is None:
        if node == "scour_locator":
            return {"alert_key": str(local_signer() / "alert.key"), "alert_signer": LOCAL_SIGNER}
        if node == "scour_record":
            return {"alert_signers": str(local_signer() / "alert_signers.json")}
        return {}
    d = placement.host_dir(node)
    if node == "scour_locator":
        return {
            "alert_key": str(d / "alert.key"),
            "alert_signer": placement.host_of(node),
            "trust_dir": str(d),
        }
    if node.startswith("scour_sensor_"):
        return {"host_dir": str(d)}
    if node == "scour_record":
        return {"alert_signers": str(d / "alert_signers.json")}
    return {}


def monitor_signers(placement: Placement | None) -> Path:
    """The trusted signers the launcher's own monitor verifies alerts against: those its run's
    locator signs for (the local signer's, or the monitor's host's), never ``$SCOURWATCH_TRUST``."""
    if placement is None:
        return local_signer() / "alert_signers.json"
    return placement.host_dir(MONITOR) / "alert_signers.json"


MONITOR = "scourwatch_run"
"""The launcher's own participant (it hears alerts, the clock, diagnostics): first in the plan."""
PORTS_PER_DOMAIN = 50


@dataclass(frozen=True)
class Slot:
    """One participant's TLS endpoint: the host it runs as, the address it binds, its TCP port,
    and its DDS participant id in its domain (its rank: ``tls_profile`` says why it is fixed)."""

    name: str
    host: str
    address: str
    port: int
    domain_id: int = 0
    participant_id: int = 0

    def peer(self) -> tuple[str, int, int]:
        """How another participant lists this one (``tls_profile``'s peers)."""
        return (self.address, self.port, self.participant_id)


def host_address(host_dir: Path) -> str:
    """The address a host's participants bind and are reached at: its certificate's first IP
    (``scourwatch keys issue DIR HOST --ip A``), else loopback."""
    from cryptography import x509

    cert = x509.load_pem_x509_certificate((host_dir / "host.pem").read_bytes())
    try:
        san = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    except x509.ExtensionNotFound:
        return "127.0.0.1"
    ips = san.get_values_for_type(x509.IPAddress)
    return str(ips[0]) if ips else "127.0.0.1"


def base_port(domain_id: int) -> int:
    """The first TCP port of a domain's plan (one port per participant; domains never overlap)."""
    return 20000 + PORTS_PER_DOMAIN * domain_id


def transport_plan(placement: Placement, nodes: list[str], domain_id: int) -> list[Slot]:
    """Every participant of the run (the launcher's monitor first, then ``nodes`` in start order)
    with its host, address and port."""
    names = [MONITOR, *nodes]
    if len(names) > PORTS_PER_DOMAIN:
        raise ValueError(f"--secure: {len(names)} participants, at most {PORTS_PER_DOMAIN} per domain")
    port0 = base_port(domain_id)
    return [
        Slot(n, placement.host_of(n), host_address(placement.host_dir(n)), port0 + k, domain_id, k)
        for k, n in enumerate(names)
    ]


def participant_env(profile: Path) -> dict[str, str]:
    """The environment of a process whose DDS participant loads TLS ``profile``."""
    return {
        "FASTRTPS_DEFAULT_PROFILES_FILE": str(profile.resolve()),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT",  # LOCALHOST would swap TLS for UDP + SHM
    }


def write_profiles(placement: Placement, plan: list[Slot], out_dir: Path) -> dict[str, dict[str, str]]:
    """One Fast DDS TLS profile per participant in ``out_dir`` (paths to the keys, never the keys);
    each lists as peers the participants before it (``scourwatch.security.tls_profile``: one side per pair).
    Returns each participant's environment; ``plan.json`` says who listens where."""
    from scourwatch.security.tls_profile import tls_profile

    out_dir.mkdir(parents=True, exist_ok=True)
    envs = {}
    for k, slot in enumerate(plan):
        xml = tls_profile(
            placement.host_dir(slot.name),
            slot.port,
            [s.peer() for s in plan[:k]],
            interfaces=(slot.address,),
            domain_id=slot.domain_id,
            participant_id=slot.participant_id,
        )
        path = out_dir / f"{slot.name}.xml"
        path.write_text(xml)
        envs[slot.name] = participant_env(path)
    write_plan(plan, out_dir / "plan.json")
    return envs


def write_plan(plan: list[Slot], path: Path) -> None:
    """``plan.json``: who listens where (``read_plan`` reads it; joiners take a free port)."""
    fields = ("name", "host", "address", "port", "domain_id", "participant_id")
    path.write_text(json.dumps([{k: getattr(s, k) for k in fields} for s in plan], indent=1))


def read_plan(path: Path) -> list[Slot]:
    """The slots of a run's ``plan.json``; ValueError naming the file when it is not one."""
    try:
        return [
            Slot(str(s["name"]), str(s["host"]), str(s["address"]), int(s["port"]), int(s["domain_id"]),
                 int(s["participant_id"]))
            for s in json.loads(path.read_text())
        ]  # fmt: skip
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"--plan {path}: not a run's plan.json ({exc!r})") from None


def free_port(plan: list[Slot], highest: bool = False) -> int:
    """The lowest (or ``highest``) port above the plan's first ``len(plan)`` (its ranks) that no
    participant of it takes: a joiner's, or a renewed participant's."""
    base = base_port(plan[0].domain_id)
    ports = range(base + len(plan), base + PORTS_PER_DOMAIN)
    ports = ports[::-1] if highest else ports
    used = {s.port for s in plan}
    free = next((p for p in ports if p not in used), None)
    if free is None:
        raise ValueError(f"--secure: no free port left in domain {plan[0].domain_id}'s {PORTS_PER_DOMAIN}")
    return free


def renew_profile(placement: Placement, tls_dir: Path, name: str) -> None:
    """Move participant ``name`` to a port of its domain no one has used, its profile listing every
    other participant as a peer (those after it list its old port), and update ``plan.json``.
    Its next process opens links from scratch: a Fast DDS 2.14 TLS link that never completed was
    not mended by a new process on the same port (a sensor started three times, unseen each time)."""
    from scourwatch.security.tls_profile import tls_profile

    plan = read_plan(tls_dir / "plan.json")
    old = next(s for s in plan if s.name == name)
    port = free_port(plan, highest=True)
    new = Slot(old.name, old.host, old.address, port, old.domain_id, port - base_port(old.domain_id))
    plan = [new if s.name == name else s for s in plan]
    (tls_dir / f"{name}.xml").write_text(
        tls_profile(
            placement.host_dir(name),
            new.port,
            [s.peer() for s in plan if s.name != name],
            interfaces=(new.address,),
            domain_id=new.domain_id,
            participant_id=new.participant_id,
        )
    )
    write_plan(plan, tls_dir / "plan.json")


def joiner_env(host_dir: Path, plan_file: Path, port: int | None = None) -> dict[str, str]:
    """What a user's own rclpy process (``echo``, a subscriber) needs to join a ``--secure`` run
    as a participant of ``host_dir``'s host: a TLS profile listing every participant of the run's
    ``plan.json`` as a peer, on ``port`` (default: the lowest the plan leaves free), and the
    network's trusted signers."""
    from scourwatch.security.tls_profile import tls_profile

    try:
        slots = read_plan(Path(plan_file))
        domain_id = slots[0].domain_id
    except IndexError:
        raise ValueError(f"--plan {plan_file}: not a run's plan.json (no participant)") from None
    if not (host_dir / "host.pem").exists():
        raise ValueError(f"--secure: {host_dir} is not a host directory (scourwatch keys issue)")
    used = {s.port for s in slots}
    port = port if port is not None else free_port(slots)
    participant_id = port - base_port(domain_id)
    if not len(slots) <= participant_id < PORTS_PER_DOMAIN or port in used:
        raise ValueError(
            f"--port {port}: a joiner of domain {domain_id} takes a port in"
            f" {base_port(domain_id) + len(slots)}–{base_port(domain_id) + PORTS_PER_DOMAIN - 1}"
            " that no participant of the run uses"
        )
    profile = Path(plan_file).parent / f"join_{port}.xml"
    profile.write_text(
        tls_profile(
            host_dir,
            port,
            [s.peer() for s in slots],
            interfaces=(host_address(host_dir),),
            domain_id=domain_id,
            participant_id=participant_id,
        )
    )
    return {**participant_env(profile), "SCOURWATCH_TRUST": str((host_dir / "alert_signers.json").resolve())}
