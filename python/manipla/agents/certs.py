"""Certificates for Zenoh's mutual TLS: a CA, and one key and certificate per identity.

An identity is a process group of a system file (the certificate's common
name is the group's name), or one of the two the deployment itself needs:
`router` (the Zenoh router clients trust to forward) and `operator`
(`manipla agents status/stop`). Every session presents its identity's
certificate and accepts only peers whose certificate the CA signed; Zenoh's
access control then grants each identity what it may send (see access).

Keys are ECDSA P-256: small, fast to make and to verify, and supported by
rustls, which Zenoh's TLS links use. A certificate carries its name as
common name and as a DNS name, both usages (server and client: a session
listens and connects with the same certificate). Files are written
atomically (a temporary file renamed into place, so a crash leaves the old
file or the new one, never half of one), private keys readable by their
owner only (0600) from the moment they exist.
"""

from __future__ import annotations

import datetime
import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

from cryptography import x509
from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

CA = "ca"
NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_-]*")  # as a process group's name
DAYS_MAX = 36500
CA_DAYS_MIN = 3650  # a CA outlives the certificates it signs: at least ten years
BACKDATE = datetime.timedelta(minutes=5)  # a host whose clock is a little behind still accepts a new certificate


@dataclass(frozen=True)
class Issued:
    """A certificate written: whose, where, until when."""

    name: str
    certificate: Path
    key: Path
    expires: datetime.datetime


def _name(common_name: str) -> x509.Name:
    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


def _usage(signs: bool) -> x509.KeyUsage:
    return x509.KeyUsage(
        digital_signature=not signs,
        content_commitment=False,
        key_encipherment=False,
        data_encipherment=False,
        key_agreement=False,
        key_cert_sign=signs,
        crl_sign=signs,
        encipher_only=False,
        decipher_only=False,
    )


def _write(path: Path, data: bytes, mode: int) -> None:
    """Write atomically: a temporary file of the final mode in the same folder, renamed over."""
    fd, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        os.fchmod(fd, mode)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def _save(folder: Path, name: str, key: ec.EllipticCurvePrivateKey, certificate: x509.Certificate) -> Issued:
    key_path, cert_path = folder / f"{name}.key", folder / f"{name}.pem"
    _write(
        key_path,
        key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption()),
        0o600,
    )
    _write(cert_path, certificate.public_bytes(serialization.Encoding.PEM), 0o644)
    return Issued(name, cert_path, key_path, certificate.not_valid_after_utc)


def make_ca(folder: Path, days: int) -> tuple[ec.EllipticCurvePrivateKey, x509.Certificate]:
    key = ec.generate_private_key(ec.SECP256R1())
    now = datetime.datetime.now(datetime.UTC)
    certificate = (
        x509.CertificateBuilder()
        .subject_name(_name("manipla agents CA"))
        .issuer_name(_name("manipla agents CA"))
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - BACKDATE)
        .not_valid_after(now + datetime.timedelta(days=max(days, CA_DAYS_MIN)))
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(_usage(signs=True), critical=True)
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()), critical=False)
        .sign(key, hashes.SHA256())
    )
    _save(folder, CA, key, certificate)
    return key, certificate


def load_ca(folder: Path) -> tuple[ec.EllipticCurvePrivateKey, x509.Certificate]:
    """The CA in `folder`, to sign more certificates with; ValueError naming what is wrong."""
    try:
        key = serialization.load_pem_private_key((folder / f"{CA}.key").read_bytes(), password=None)
        certificate = x509.load_pem_x509_certificate((folder / f"{CA}.pem").read_bytes())
    except (OSError, ValueError, TypeError) as exc:
        raise ValueError(
            f"--out: the CA in {folder} cannot be used ({exc}); give --new-ca to make a new one "
            "(every certificate it signed then stops being accepted)"
        ) from None
    if not isinstance(key, ec.EllipticCurvePrivateKey) or key.public_key() != certificate.public_key():
        raise ValueError(f"--out: {folder / (CA + '.key')} is not the key of {folder / (CA + '.pem')}")
    return key, certificate


def issue(folder: Path, name: str, days: int, ca_key: ec.EllipticCurvePrivateKey, ca: x509.Certificate) -> Issued:
    """A key and a certificate for `name`, signed by the CA, valid `days` (never past the CA)."""
    key = ec.generate_private_key(ec.SECP256R1())
    now = datetime.datetime.now(datetime.UTC)
    until = min(now + datetime.timedelta(days=days), ca.not_valid_after_utc)
    certificate = (
        x509.CertificateBuilder()
        .subject_name(_name(name))
        .issuer_name(ca.subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - BACKDATE)
        .not_valid_after(until)
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(_usage(signs=False), critical=True)
        .add_extension(
            x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]), critical=False
        )
        .add_extension(x509.SubjectAlternativeName([x509.DNSName(name)]), critical=False)
        .add_extension(x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_key.public_key()), critical=False)
        .sign(ca_key, hashes.SHA256())
    )
    return _save(folder, name, key, certificate)


def check_names(names: list[str]) -> None:
    if not names:
        raise ValueError("--group: name at least one agent group (a process group of the system file)")
    for name in names:
        if not NAME.fullmatch(name):
            raise ValueError(f"--group: {name!r} must be letters, digits, '_' or '-' (a process group's name)")
        if name == CA:
            raise ValueError(f"--group: {name!r} names the CA's own files; pick another name")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"--group: {repeated[0]!r} is given more than once")


def common_name(certificate: x509.Certificate) -> str:
    names = certificate.subject.get_attributes_for_oid(NameOID.COMMON_NAME)
    return str(names[0].value) if names else ""


def check_identity(ca_path: Path, certificate_path: Path, key_path: Path, name: str) -> None:
    """That a session can present `name`'s certificate: readable, signed by the CA, valid now, for
    `name`, with its key. Zenoh would otherwise fail the handshake with nothing said, or the
    access control deny every message of a certificate made for another name."""
    ca = load_certificate(ca_path, "zenoh.tls.ca")
    certificate = load_certificate(certificate_path, "zenoh.tls.certificate")
    try:
        certificate.verify_directly_issued_by(ca)
    except (InvalidSignature, ValueError, TypeError) as exc:
        raise ValueError(
            f"zenoh.tls.certificate: {certificate_path} is not signed by the CA {ca_path} ({type(exc).__name__})"
        ) from None
    now = datetime.datetime.now(datetime.UTC)
    if not certificate.not_valid_before_utc <= now <= certificate.not_valid_after_utc:
        raise ValueError(
            f"zenoh.tls.certificate: {certificate_path} is valid from {certificate.not_valid_before_utc:%Y-%m-%d} "
            f"to {certificate.not_valid_after_utc:%Y-%m-%d}, not now (make a new one: manipla agents certs)"
        )
    if common_name(certificate) != name:
        raise ValueError(
            f"zenoh.tls.certificate: {certificate_path} is {common_name(certificate)!r}'s, not {name!r}'s "
            "(its common name must be the name of the process group it serves)"
        )
    try:
        key = serialization.load_pem_private_key(key_path.read_bytes(), password=None)
    except (OSError, ValueError, TypeError) as exc:
        raise ValueError(f"zenoh.tls.key: {key_path}: {getattr(exc, 'strerror', None) or exc}") from None
    if key.public_key() != certificate.public_key():
        raise ValueError(f"zenoh.tls.key: {key_path} is not the key of {certificate_path}")


def load_certificate(path: Path, field: str) -> x509.Certificate:
    try:
        return x509.load_pem_x509_certificate(path.read_bytes())
    except OSError as exc:
        raise ValueError(f"{field}: {path}: {exc.strerror or exc}") from None
    except ValueError:
        raise ValueError(f"{field}: {path} is not a PEM certificate") from None


def make(folder: Path, names: list[str], days: int, new_ca: bool = False) -> tuple[Issued, bool, list[Issued]]:
    """The CA (made, or the one already in `folder`) and a certificate for each name: (CA, whether
    it was made now, the certificates). An existing CA is never replaced unless `new_ca`."""
    check_names(names)
    if not isinstance(days, int) or not 1 <= days <= DAYS_MAX:
        raise ValueError(f"--days: {days!r} is not a whole number of days in 1..{DAYS_MAX}")
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"--out: {folder} is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True, mode=0o700)
    except OSError as exc:
        raise ValueError(f"--out: {folder}: {exc.strerror or exc}") from None
    made = new_ca or not any(p.exists() for p in (folder / f"{CA}.key", folder / f"{CA}.pem"))
    try:
        ca_key, ca = make_ca(folder, days) if made else load_ca(folder)
        issued = [issue(folder, name, days, ca_key, ca) for name in names]
    except OSError as exc:
        raise ValueError(f"--out: {folder}: {exc.strerror or exc}") from None
    return Issued(CA, folder / f"{CA}.pem", folder / f"{CA}.key", ca.not_valid_after_utc), made, issued
