"""Who a sensor host is, checked by the locator against the network's CA and its current CRL.

Fast DDS's TLS checks a peer's certificate chain at the handshake but has no revocation list: a
revoked host still connects. So each sensor node also announces itself on ``/scour/identity``
(``scour_msgs/HostIdentity``): its host certificate and an ECDSA signature by the host's key over
its node and sensor names, the stamp and the certificate (proving it holds the key). The locator
verifies every announcement against the CA and the CRL it was handed — again whenever the CRL
file changes — and a sensor that fails (revoked, another CA's, expired, a bad signature, none at
all) is offline: its blocks are not used, the decisions go on with the rest.

Pure: works on any object with the HostIdentity attributes; no rclpy.
"""

from __future__ import annotations

import datetime as dt
import struct
from pathlib import Path
from typing import Any

from cryptography import x509
from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import hashes
from cryptography.hazmat.primitives.asymmetric import ec

from msgs_schema.signing import pack_str

DOMAIN_TAG = b"scourwatch/HostIdentity/v1\x00"
"""Prefixed to what is signed: an identity signature never verifies as anything else."""


def signed_bytes(msg: Any) -> bytes:
    """The bytes an identity's signature covers: tag, node, sensor, stamp, certificate."""
    stamp = msg.header.stamp
    return b"".join(
        [
            DOMAIN_TAG,
            pack_str(str(msg.node)),
            pack_str(str(msg.sensor)),
            struct.pack("<iI", int(stamp.sec), int(stamp.nanosec)),
            pack_str(str(msg.certificate_pem)),
        ]
    )


def sign(msg: Any, host_key: ec.EllipticCurvePrivateKey) -> bytes:
    """The host key's signature of ``msg`` (the caller puts it in ``msg.signature``)."""
    return host_key.sign(signed_bytes(msg), ec.ECDSA(hashes.SHA256()))


def verify_peer(
    ca_pem: bytes, crl_pem: bytes | None, cert_pem: bytes, at: dt.datetime | None = None
) -> str | None:
    """Why this certificate must not be trusted (None: it may): not issued by the CA, outside its
    validity, a CA certificate, or revoked by the CA's CRL (whose own signature is checked)."""
    ca = x509.load_pem_x509_certificate(ca_pem)
    try:
        cert = x509.load_pem_x509_certificate(cert_pem)
    except ValueError as exc:
        return f"not a certificate ({exc})"
    try:
        cert.verify_directly_issued_by(ca)
    except (ValueError, TypeError, InvalidSignature) as exc:
        return f"not issued by {ca.subject.rfc4514_string()} ({type(exc).__name__})"
    when = at or dt.datetime.now(dt.UTC)
    if not cert.not_valid_before_utc <= when <= cert.not_valid_after_utc:
        start, end = cert.not_valid_before_utc, cert.not_valid_after_utc
        return f"outside its validity ({start:%Y-%m-%d} – {end:%Y-%m-%d})"
    if cert.extensions.get_extension_for_class(x509.BasicConstraints).value.ca:
        return "a CA certificate, not a host's"
    if crl_pem is not None:
        try:
            crl = x509.load_pem_x509_crl(crl_pem)
        except ValueError as exc:
            return f"the CRL cannot be read ({exc}; refusing to trust anything against it)"
        if not crl.is_signature_valid(ca.public_key()):  # type: ignore[arg-type]
            return "the CRL is not signed by the CA (refusing to trust anything against it)"
        entry = crl.get_revoked_certificate_by_serial_number(cert.serial_number)
        if entry is not None:
            return f"revoked on {entry.revocation_date_utc:%Y-%m-%d %H:%M} UTC"
    return None


def host_of(cert_pem: str | bytes) -> str:
    """The host a certificate names (its CN), '' if it cannot be read."""
    try:
        cert = x509.load_pem_x509_certificate(cert_pem.encode() if isinstance(cert_pem, str) else cert_pem)
        names = cert.subject.get_attributes_for_oid(x509.NameOID.COMMON_NAME)
    except ValueError:
        return ""
    return str(names[0].value) if names else ""


def verify(msg: Any, ca_pem: bytes, crl_pem: bytes | None) -> str | None:
    """Why this identity must not be trusted (None: it may): its certificate fails
    ``verify_peer``, or its signature is not by that certificate's key over these fields."""
    cert_pem = str(msg.certificate_pem).encode()
    why = verify_peer(ca_pem, crl_pem, cert_pem)
    if why is not None:
        return f"certificate of {host_of(cert_pem) or '?'}: {why}"
    key = x509.load_pem_x509_certificate(cert_pem).public_key()
    if not isinstance(key, ec.EllipticCurvePublicKey):
        return "the certificate's key is not ECDSA"
    try:
        key.verify(bytes(msg.signature), signed_bytes(msg), ec.ECDSA(hashes.SHA256()))
    except InvalidSignature:
        return f"bad signature by {host_of(cert_pem)} (not made with its key, or a field changed)"
    return None


class Trust:
    """The network's CA and the CRL file a locator checks identities against; the CRL is re-read
    when its file changes (a host revoked while the graph runs is refused from then on)."""

    def __init__(self, directory: str) -> None:
        self.directory = Path(directory)
        try:
            self.ca_pem = (self.directory / "ca.pem").read_bytes()
            x509.load_pem_x509_certificate(self.ca_pem)
        except (OSError, ValueError) as exc:
            raise ValueError(f"trust_dir {directory}: no readable ca.pem ({exc})") from None
        self.crl_path = self.directory / "crl.pem"
        self._stat: tuple[float, int] | None = None
        self.crl_pem: bytes | None = None
        self.refresh()

    def refresh(self) -> bool:
        """Re-read the CRL if its file changed; whether it did."""
        try:
            st = self.crl_path.stat()
            stat = (st.st_mtime, st.st_size)
        except OSError:
            stat = None
        if stat == self._stat and self._stat is not None:
            return False
        self._stat = stat
        try:
            self.crl_pem = self.crl_path.read_bytes()
        except OSError:
            self.crl_pem = b"" if self.crl_path.exists() else None
        return True

    def check(self, msg: Any) -> str | None:
        """Why this identity is refused (None: accepted); an unreadable CRL refuses everything."""
        if self.crl_pem == b"":
            return f"{self.crl_path} cannot be read (refusing every host until it can)"
        try:
            return verify(msg, self.ca_pem, self.crl_pem)
        except (ValueError, TypeError) as exc:
            return f"unreadable identity ({exc})"


def load_host(host_dir: str) -> tuple[str, ec.EllipticCurvePrivateKey]:
    """A host directory's certificate (PEM text) and private key (``scourwatch keys issue``)."""
    from cryptography.hazmat.primitives import serialization

    d = Path(host_dir)
    try:
        cert_pem = (d / "host.pem").read_text()
        x509.load_pem_x509_certificate(cert_pem.encode())
        key = serialization.load_pem_private_key((d / "host.key").read_bytes(), password=None)
    except (OSError, ValueError) as exc:
        raise ValueError(f"host_dir {host_dir}: no readable host.pem and host.key ({exc})") from None
    if not isinstance(key, ec.EllipticCurvePrivateKey):
        raise ValueError(f"host_dir {host_dir}: host.key is not an ECDSA key")
    return cert_pem, key
