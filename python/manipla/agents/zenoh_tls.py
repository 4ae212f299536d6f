"""The `tls` part of a system file's `zenoh` section: mutual TLS on every link.

    zenoh:
      mode: client
      connect: [tls/router.lan:7447]
      tls:
        ca: certs/ca.pem              # the CA that signed every certificate (manipla agents certs)
        certificate: certs/{group}.pem
        key: certs/{group}.key

Paths are relative to the system file's folder. `{group}` stands for the
identity of the session: each process group presents the certificate made
for its own name, `manipla agents status/stop` the `operator`'s, a router
the `router`'s (a launcher watching its processes uses its first group's).
So one file serves every host, and a host holds only the keys of the groups
it runs. The CA is checked when the file is loaded; a certificate and its key
when a session is about to present them (a host lacks the others' keys).

Both sides of every link present a certificate the CA signed (Zenoh's
`enable_mtls`); a session without one, or with one of another CA, gets no
link at all. Server names are not checked (`verify_name_on_connect` off): a
certificate names a group, not a host, and what each name may do is the
access control's business (see access). Only TLS links are opened or
accepted (`transport.link.protocols`), so no endpoint of another protocol
can slip in beside them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..core import InputError

KEYS = ("ca", "certificate", "key")
GROUP = "{group}"
ROUTER, OPERATOR = "router", "operator"  # the identities beside the process groups


class TlsSettingsError(InputError):
    """A `zenoh.tls` section that cannot be used; the message names the field."""


def _path(section: dict, field: str, base: Path) -> str:
    value = section.get(field)
    if value is None:
        raise TlsSettingsError(f"zenoh.tls.{field}: missing (give ca, certificate and key)")
    if not isinstance(value, str) or not value.strip():
        raise TlsSettingsError(f"zenoh.tls.{field}: expected a path, got {value!r}")
    return str(base / value)


@dataclass(frozen=True)
class TlsSettings:
    ca: Path
    certificate: str  # a path with {group} in it
    key: str

    @classmethod
    def parse(cls, section, base: Path) -> TlsSettings | None:
        if section is None:
            return None
        if not isinstance(section, dict):
            raise TlsSettingsError(
                f"zenoh.tls: expected a mapping (ca, certificate, key), got {type(section).__name__}"
            )
        unknown = set(map(str, section)) - set(KEYS)
        if unknown:
            raise TlsSettingsError(f"zenoh.tls: unknown field(s) {sorted(unknown)}; allowed: {list(KEYS)}")
        ca, certificate, key = (_path(section, field, base) for field in KEYS)
        for field, template in (("certificate", certificate), ("key", key)):
            if template.count(GROUP) != 1:
                raise TlsSettingsError(
                    f"zenoh.tls.{field}: {section[field]!r} must name {GROUP} once: each process "
                    f"group presents its own certificate (e.g. certs/{GROUP}.pem)"
                )
        from .certs import load_certificate

        try:
            load_certificate(Path(ca), "zenoh.tls.ca")
        except ValueError as exc:
            raise TlsSettingsError(str(exc)) from None
        return cls(Path(ca), certificate, key)

    def files(self, identity: str) -> tuple[Path, Path]:
        """The certificate and key `identity` presents."""
        return Path(self.certificate.replace(GROUP, identity)), Path(self.key.replace(GROUP, identity))

    def check(self, identity: str) -> None:
        """That `identity` can present its certificate (readable, the CA's, its own, valid now)."""
        from .certs import check_identity

        check_identity(self.ca, *self.files(identity), identity)

    def entries(self, identity: str) -> dict[str, object]:
        """Zenoh configuration for mutual TLS as `identity`, on TLS links only."""
        certificate, key = (str(p) for p in self.files(identity))
        tls = {
            "root_ca_certificate": str(self.ca),
            "listen_certificate": certificate,
            "listen_private_key": key,
            "connect_certificate": certificate,
            "connect_private_key": key,
            "enable_mtls": True,
            "verify_name_on_connect": False,
        }
        return {"transport/link/protocols": ["tls"], **{f"transport/link/tls/{k}": v for k, v in tls.items()}}

    def to_json(self) -> dict[str, str]:
        return {"ca": str(self.ca), "certificate": self.certificate, "key": self.key}
