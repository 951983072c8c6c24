"""The network's own certificate authority: per-host TLS keys, revocation (``scourwatch keys``).

A key directory holds ``ca/`` (the CA's key, certificate, CRL and ``index.json`` of what it
issued) and one ``hosts/HOST/`` per host: exactly what that host needs and nothing another host
needs — its private key, its certificate, its alert-signing key (Ed25519, ``alert.key``), the
CA's certificate, the current CRL and the trusted alert signers (``alert_signers.json``: every
host in force, by public key). Copy ``hosts/HOST/`` to HOST; the CA's key never leaves the
machine that made it.

Keys are ECDSA P-256 (what the OpenSSL 1.1.1 inside Fast DDS's TLS speaks), certificates X.509 v3
with the host as CN and DNS SAN, for both TLS roles (a Fast DDS TCP participant is a server to
some peers and a client to others). Private keys are written 0600 and never printed.
"""

from __future__ import annotations

import datetime as dt
import ipaddress
import json
import os
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from bridge_model.errors import UserError
from msgs_schema import signing
from msgs_schema.identity import verify_peer

__all__ = ["Issued", "KeyDir", "KeysError", "verify_peer"]

HOST_NAME = re.compile(
    r"^[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?(\.[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?)*$"
)
CA_DAYS = 3650
HOST_DAYS = 365
CRL_DAYS = 30


class KeysError(UserError, ValueError):
    """A key directory used wrongly (no CA yet, a host issued twice, an unknown host, …)."""


@dataclass(frozen=True)
class Issued:
    """One certificate the CA issued (a row of ``ca/index.json``)."""

    host: str
    serial: int
    not_after: str  # ISO 8601, UTC
    revoked_at: str | None = None


def _now() -> dt.datetime:
    return dt.datetime.now(dt.UTC).replace(microsecond=0)


def write_private_key(path: Path, key: ec.EllipticCurvePrivateKey | Ed25519PrivateKey) -> None:
    """Write a private key readable by its owner only (created 0600, never wider for an instant)."""
    data = key.private_bytes(
        serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption()
    )
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "wb") as f:
        f.write(data)


def _write_public(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    tmp.replace(path)


def _name(common_name: str) -> x509.Name:
    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


class KeyDir:
    """A key directory (``scourwatch keys init DIR`` made it)."""

    def __init__(self, root: Path | str) -> None:
        self.root = Path(root)
        self.ca_dir = self.root / "ca"

    # --- the CA ---------------------------------------------------------------------------
    def init(self, name: str = "scourwatch network CA", days: int = CA_DAYS) -> x509.Certificate:
        """Make the CA: its key (0600), a self-signed certificate, an empty CRL."""
        if (self.ca_dir / "ca.key").exists():
            raise KeysError(f"{self.ca_dir}: a CA already exists here (one CA per network)")
        if days < 1:
            raise KeysError(f"--days must be ≥ 1, got {days}")
        key = ec.generate_private_key(ec.SECP256R1())
        now = _now()
        cert = (
            x509.CertificateBuilder()
            .subject_name(_name(name))
            .issuer_name(_name(name))
            .public_key(key.public_key())
            .serial_number(x509.random_serial_number())
            .not_valid_before(now - dt.timedelta(minutes=5))
            .not_valid_after(now + dt.timedelta(days=days))
            .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
            .add_extension(
                x509.KeyUsage(False, False, False, False, False, True, True, False, False), critical=True
            )
            .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()), critical=False)
            .sign(key, hashes.SHA256())
        )
        write_private_key(self.ca_dir / "ca.key", key)
        _write_public(self.ca_dir / "ca.pem", cert.public_bytes(serialization.Encoding.PEM))
        self._save_index([])
        self._write_crl(key, cert, [])
        self._publish({})
        return cert

    def _ca(self) -> tuple[ec.EllipticCurvePrivateKey, x509.Certificate]:
        if not (self.ca_dir / "ca.key").exists():
            raise KeysError(f"{self.root}: no CA here (run `scourwatch keys init {self.root}` first)")
        key = serialization.load_pem_private_key((self.ca_dir / "ca.key").read_bytes(), password=None)
        assert isinstance(key, ec.EllipticCurvePrivateKey)
        return key, x509.load_pem_x509_certificate((self.ca_dir / "ca.pem").read_bytes())

    # --- the index ------------------------------------------------------------------------
    def index(self) -> list[Issued]:
        path = self.ca_dir / "index.json"
        if not path.exists():
            raise KeysError(f"{self.root}: no CA here (run `scourwatch keys init {self.root}` first)")
        return [Issued(**row) for row in json.loads(path.read_text())]

    def _save_index(self, rows: list[Issued]) -> None:
        _write_public(self.ca_dir / "index.json", json.dumps([r.__dict__ for r in rows], indent=1).encode())

    # --- hosts ----------------------------------------------------------------------------
    def host_dir(self, host: str) -> Path:
        return self.root / "hosts" / host

    def issue(self, host: str, ips: tuple[str, ...] = (), days: int = HOST_DAYS) -> Path:
        """A host's key (0600) and certificate signed by the CA, in ``hosts/HOST/`` with the CA's
        certificate and the CRL. A host whose certificate is in force is refused (revoke first)."""
        if not HOST_NAME.match(host) or len(host) > 253:
            raise KeysError(f"host name {host!r}: letters, digits, '-' and '.' only (a DNS name)")
        if days < 1:
            raise KeysError(f"--days must be ≥ 1, got {days}")
        try:
            addresses = [ipaddress.ip_address(ip) for ip in ips]
        except ValueError as exc:
            raise KeysError(f"--ip: {exc}") from None
        ca_key, ca_cert = self._ca()
        issued = self.index()
        if any(r.host == host and r.revoked_at is None for r in issued):
            raise KeysError(f"{host}: already has a certificate in force (revoke it first to re-issue)")
        key = ec.generate_private_key(ec.SECP256R1())
        now = _now()
        san: list[x509.GeneralName] = [x509.DNSName(host)] + [x509.IPAddress(a) for a in addresses]
        serial = x509.random_serial_number()
        cert = (
            x509.CertificateBuilder()
            .subject_name(_name(host))
            .issuer_name(ca_cert.subject)
            .public_key(key.public_key())
            .serial_number(serial)
            .not_valid_before(now - dt.timedelta(minutes=5))
            .not_valid_after(now + dt.timedelta(days=days))
            .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
            .add_extension(
                x509.KeyUsage(True, False, True, False, True, False, False, False, False), critical=True
            )
            .add_extension(
                x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]),
                critical=False,
            )
            .add_extension(x509.SubjectAlternativeName(san), critical=False)
            .add_extension(
                x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_cert.public_key()),  # type: ignore[arg-type]
                critical=False,
            )
            .sign(ca_key, hashes.SHA256())
        )
        out = self.host_dir(host)
        if out.exists():  # a revoked host's old files: replaced, never reused
            shutil.rmtree(out)
        write_private_key(out / "host.key", key)
        _write_public(out / "host.pem", cert.public_bytes(serialization.Encoding.PEM))
        alert_key = signing.new_key()
        write_private_key(out / "alert.key", alert_key)
        shutil.copyfile(self.ca_dir / "ca.pem", out / "ca.pem")
        self._save_index([*issued, Issued(host, serial, cert.not_valid_after_utc.isoformat())])
        signers = self._signers()
        signers[host] = signing.public_b64(alert_key)
        self._publish(signers)
        return out

    def revoke(self, host: str) -> Issued:
        """Revoke the host's certificate in force: a new CRL (signed by the CA) listing it, copied
        into every host directory. Hand ``crl.pem`` to every host; its verifier then refuses it."""
        ca_key, ca_cert = self._ca()
        rows = self.index()
        live = [i for i, r in enumerate(rows) if r.host == host and r.revoked_at is None]
        if not live:
            known = sorted({r.host for r in rows})
            raise KeysError(
                f"{host}: no certificate in force to revoke (issued: {', '.join(known) or 'none'})"
            )
        i = live[-1]
        rows[i] = Issued(rows[i].host, rows[i].serial, rows[i].not_after, _now().isoformat())
        self._save_index(rows)
        self._write_crl(ca_key, ca_cert, [r for r in rows if r.revoked_at])
        signers = self._signers()
        signers.pop(host, None)  # its alerts are no longer trusted by anyone who takes the new list
        self._publish(signers)
        return rows[i]

    def _signers(self) -> dict[str, str]:
        path = self.ca_dir / "alert_signers.json"
        return dict(json.loads(path.read_text())) if path.exists() else {}

    def _publish(self, signers: dict[str, str]) -> None:
        """The CRL and the trusted alert signers, into ``ca/`` and every host directory."""
        _write_public(
            self.ca_dir / "alert_signers.json", json.dumps(signers, indent=1, sort_keys=True).encode()
        )
        hosts = self.root / "hosts"
        for d in hosts.iterdir() if hosts.exists() else ():
            if (d / "ca.pem").exists():
                shutil.copyfile(self.ca_dir / "crl.pem", d / "crl.pem")
                shutil.copyfile(self.ca_dir / "alert_signers.json", d / "alert_signers.json")

    def _write_crl(
        self, key: ec.EllipticCurvePrivateKey, cert: x509.Certificate, revoked: list[Issued]
    ) -> None:
        now = _now()
        builder = (
            x509.CertificateRevocationListBuilder()
            .issuer_name(cert.subject)
            .last_update(now)
            .next_update(now + dt.timedelta(days=CRL_DAYS))
        )
        for r in revoked:
            assert r.revoked_at is not None
            builder = builder.add_revoked_certificate(
                x509.RevokedCertificateBuilder()
                .serial_number(r.serial)
                .revocation_date(dt.datetime.fromisoformat(r.revoked_at))
                .build()
            )
        crl = builder.sign(key, hashes.SHA256())
        _write_public(self.ca_dir / "crl.pem", crl.public_bytes(serialization.Encoding.PEM))
