"""Zenoh session settings from a system file's `zenoh` section, checked before anything starts.

    zenoh:
      mode: peer                      # peer (default) or client
      listen: [tcp/0.0.0.0:7447]      # peer only: where the launcher's session listens
      connect: [tcp/10.0.0.5:7447]    # routers or peers every session connects to
      prefix: manipla                 # key-expression prefix of every topic and query
      tls: {ca: certs/ca.pem, certificate: certs/{group}.pem, key: certs/{group}.key}   # see zenoh_tls

Nothing listens or connects beyond loopback unless this section says so.
With no section, the launcher listens on a free loopback port, every agent
process on a loopback port of its own, and each process connects to the
launcher and to every other process (a full mesh on 127.0.0.1): Zenoh's
scouting — multicast and gossip — is off in every session, so a session
talks only to the endpoints named here and learns of no other address.
Across hosts, run a Zenoh router (zenohd) and give the system
`mode: client` with `connect: [tcp/ROUTER:7447]`: clients listen nowhere.
A `listen` on another address is the one way to open the launcher to
other hosts (for a viewer or an operator's queries there). With `tls`
every link is mutual TLS — endpoints are tls/..., the loopback mesh too —
and each session presents the certificate of its identity (its process
group; see zenoh_tls).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from ..core import InputError
from .zenoh_tls import OPERATOR, TlsSettings, TlsSettingsError

MODES = ("peer", "client")
KEYS = {"mode", "listen", "connect", "prefix", "tls"}
_NETWORK = re.compile(r"^(tcp|udp|tls|quic|ws)/(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.\-]+):(\d+)$")
_UNIX = re.compile(r"^unixsock-stream/.+$")
_ANY_HOST = {"0.0.0.0": "127.0.0.1", "[::]": "[::1]"}


class ZenohSettingsError(InputError):
    """A `zenoh` section that cannot be used; the message names the field and the fix."""


def _over_tls(endpoints: tuple[str, ...], field: str) -> None:
    for endpoint in endpoints:
        if not endpoint.startswith("tls/"):
            raise ZenohSettingsError(
                f"zenoh.{field}: {endpoint!r} is not a tls/HOST:PORT endpoint: with zenoh.tls every link is mutual TLS"
            )


def _endpoint(value, field: str) -> str:
    if not isinstance(value, str):
        raise ZenohSettingsError(f"zenoh.{field}: endpoint {value!r} is not a string")
    network = _NETWORK.match(value)
    if network is None and not _UNIX.match(value):
        raise ZenohSettingsError(
            f"zenoh.{field}: {value!r} is not an endpoint like tcp/HOST:PORT "
            "(protocols tcp, udp, tls, quic, ws; or unixsock-stream/PATH)"
        )
    if network is not None and not 1 <= int(network.group(3)) <= 65535:
        raise ZenohSettingsError(f"zenoh.{field}: port {network.group(3)} of {value!r} is not in 1..65535")
    return value


def _endpoints(section: dict, field: str) -> tuple[str, ...]:
    values = section.get(field, [])
    if isinstance(values, str):
        raise ZenohSettingsError(
            f"zenoh.{field}: expected a list of endpoints, got the string {values!r} (write [{values}])"
        )
    if not isinstance(values, list):
        raise ZenohSettingsError(f"zenoh.{field}: expected a list of endpoints, got {type(values).__name__}")
    return tuple(_endpoint(v, field) for v in values)


@dataclass(frozen=True)
class ZenohSettings:
    mode: str = "peer"
    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    prefix: str = "manipla"
    tls: TlsSettings | None = None
    identity: str = ""  # whose certificate the session presents (with tls)

    @classmethod
    def parse(cls, section, base: Path = Path(".")) -> ZenohSettings:
        """The settings of a `zenoh` section; `base` is the folder TLS paths are relative to."""
        if section is None:
            return cls()
        if not isinstance(section, dict):
            raise ZenohSettingsError(f"zenoh: expected a mapping, got {type(section).__name__}")
        unknown = set(section) - KEYS
        if unknown:
            raise ZenohSettingsError(f"zenoh: unknown field(s) {sorted(unknown)}; allowed: {sorted(KEYS)}")
        mode = section.get("mode", "peer")
        if mode not in MODES:
            raise ZenohSettingsError(f"zenoh.mode: {mode!r} is not one of {', '.join(MODES)}")
        listen, connect = _endpoints(section, "listen"), _endpoints(section, "connect")
        if mode == "client" and listen:
            raise ZenohSettingsError(
                "zenoh.listen: a client does not listen (it reaches others through "
                "its router); use mode: peer, or drop listen"
            )
        if mode == "client" and not connect:
            raise ZenohSettingsError("zenoh.connect: a client needs the endpoint of a router to connect to")
        prefix = section.get("prefix", "manipla")
        if not isinstance(prefix, str) or not prefix or prefix.strip("/") != prefix or any(c in prefix for c in "*$?#"):
            raise ZenohSettingsError(
                f"zenoh.prefix: {prefix!r} must be a non-empty key expression without wildcards or leading/trailing '/'"
            )
        try:
            tls = TlsSettings.parse(section.get("tls"), base)
        except TlsSettingsError as exc:
            raise ZenohSettingsError(str(exc)) from None
        if tls is not None:
            _over_tls(listen, "listen")
            _over_tls(connect, "connect")
        return cls(mode, listen, connect, prefix, tls)

    def to_json(self) -> dict:
        """What parse reads back (an operator's session: where to connect, as whom)."""
        return {
            "mode": self.mode,
            "connect": list(self.connect),
            "prefix": self.prefix,
            **({} if self.tls is None else {"tls": self.tls.to_json()}),
        }

    def sessions(self, free_port: Callable[[], int], groups: Sequence[str] = ()) -> Sessions:
        """Every session of a run: the launcher's, each process group's and an operator's.

        A client reaches everything through its routers and listens nowhere.
        Peers form an explicit mesh on loopback: the launcher listens where
        told (a free loopback port unless told), each group on a free
        loopback port, and each connects to the launcher (a listen-on-any
        address reached through loopback) and to every other group. An
        operator's session (state queries, requests) listens nowhere and
        connects to all of them. With TLS every one of these links is TLS, and
        each session is its group's identity (the launcher's that of its
        first group, the operator's `operator`)."""
        first = groups[0] if groups else ""
        if self.mode == "client":
            return Sessions(self._as(first), {g: self._as(g) for g in groups}, self._as(OPERATOR))
        protocol = "tcp" if self.tls is None else "tls"
        launcher = self.listen or (f"{protocol}/127.0.0.1:{free_port()}",)
        own = {g: f"{protocol}/127.0.0.1:{free_port()}" for g in groups}
        hub = tuple(_local(e) for e in launcher)
        members = {
            g: self._as(g, listen=(own[g],), connect=hub + tuple(e for h, e in own.items() if h != g) + self.connect)
            for g in groups
        }
        operator = self._as(OPERATOR, listen=(), connect=hub + tuple(own.values()) + self.connect)
        return Sessions(self._as(first, listen=launcher), members, operator)

    def _as(self, identity: str, **changes) -> ZenohSettings:
        """These settings for a session of `identity` (which only TLS has)."""
        return replace(self, identity=identity if self.tls is not None else "", **changes)


@dataclass(frozen=True)
class Sessions:
    """The sessions of one run: where each listens and whom it connects to."""

    launcher: ZenohSettings
    groups: dict[str, ZenohSettings]
    operator: ZenohSettings

    def listening(self) -> list[str]:
        """Every endpoint a session of this run listens on, the launcher's first."""
        return [*self.launcher.listen, *(e for g in self.groups.values() for e in g.listen)]


def _local(endpoint: str) -> str:
    protocol, _, address = endpoint.partition("/")
    host, _, port = address.rpartition(":")
    return f"{protocol}/{_ANY_HOST.get(host, host)}:{port}" if port.isdigit() else endpoint
