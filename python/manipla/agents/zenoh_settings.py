"""Zenoh session settings from a system file's `zenoh` section, checked before anything starts.

    zenoh:
      mode: peer                      # peer (default) or client
      listen: [tcp/0.0.0.0:7447]      # peer only: where the launcher's session listens
      connect: [tcp/10.0.0.5:7447]    # routers or peers every session connects to
      prefix: manipla                 # key-expression prefix of every topic and query

One host needs none of it: the launcher listens on a free loopback port and
its agents connect there. Across hosts, run a Zenoh router (zenohd) and give
the system `mode: client` with `connect: [tcp/ROUTER:7447]`, or keep peers
and `listen` on an address the other hosts reach. Multicast scouting stays
off either way, so a session talks only to the endpoints named here.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, replace

MODES = ("peer", "client")
KEYS = {"mode", "listen", "connect", "prefix"}
_NETWORK = re.compile(r"^(tcp|udp|tls|quic|ws)/(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.\-]+):(\d+)$")
_UNIX = re.compile(r"^unixsock-stream/.+$")
_ANY_HOST = {"0.0.0.0": "127.0.0.1", "[::]": "[::1]"}


class ZenohSettingsError(ValueError):
    """A `zenoh` section that cannot be used; the message names the field and the fix."""


def _endpoint(value, field: str) -> str:
    if not isinstance(value, str):
        raise ZenohSettingsError(f"zenoh.{field}: endpoint {value!r} is not a string")
    network = _NETWORK.match(value)
    if network is None and not _UNIX.match(value):
        raise ZenohSettingsError(f"zenoh.{field}: {value!r} is not an endpoint like tcp/HOST:PORT "
                                 "(protocols tcp, udp, tls, quic, ws; or unixsock-stream/PATH)")
    if network is not None and not 1 <= int(network.group(3)) <= 65535:
        raise ZenohSettingsError(f"zenoh.{field}: port {network.group(3)} of {value!r} is not in 1..65535")
    return value


def _endpoints(section: dict, field: str) -> tuple[str, ...]:
    values = section.get(field, [])
    if isinstance(values, str):
        raise ZenohSettingsError(f"zenoh.{field}: expected a list of endpoints, got the string {values!r} "
                                 f"(write [{values}])")
    if not isinstance(values, list):
        raise ZenohSettingsError(f"zenoh.{field}: expected a list of endpoints, got {type(values).__name__}")
    return tuple(_endpoint(v, field) for v in values)


@dataclass(frozen=True)
class ZenohSettings:
    mode: str = "peer"
    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    prefix: str = "manipla"

    @classmethod
    def parse(cls, section) -> ZenohSettings:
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
            raise ZenohSettingsError("zenoh.listen: a client does not listen (it reaches others through "
                                     "its router); use mode: peer, or drop listen")
        if mode == "client" and not connect:
            raise ZenohSettingsError("zenoh.connect: a client needs the endpoint of a router to connect to")
        prefix = section.get("prefix", "manipla")
        if not isinstance(prefix, str) or not prefix or prefix.strip("/") != prefix \
                or any(c in prefix for c in "*$?#"):
            raise ZenohSettingsError(f"zenoh.prefix: {prefix!r} must be a non-empty key expression "
                                     "without wildcards or leading/trailing '/'")
        return cls(mode, listen, connect, prefix)

    def sessions(self, free_port: Callable[[], int]) -> tuple[ZenohSettings, ZenohSettings]:
        """(the launcher's session, each agent process's session).

        A client reaches everything through its routers. A peer launcher
        listens (on a free loopback port unless told where) and the agents
        connect to it, reaching a listen-on-any address through loopback."""
        if self.mode == "client":
            return self, self
        listen = self.listen or (f"tcp/127.0.0.1:{free_port()}",)
        local = tuple(_local(e) for e in listen)
        return replace(self, listen=listen), replace(self, listen=(), connect=local + self.connect)


def _local(endpoint: str) -> str:
    protocol, _, address = endpoint.partition("/")
    host, _, port = address.rpartition(":")
    return f"{protocol}/{_ANY_HOST.get(host, host)}:{port}" if port.isdigit() else endpoint
