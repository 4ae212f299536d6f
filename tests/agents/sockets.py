"""The internet sockets a process holds, read from /proc (Linux): what it listens on, whom it talks to.

A process's open files name its sockets by inode (`socket:[N]`); the
network namespace's tables (/proc/PID/net/tcp, tcp6, udp, udp6) give each
inode's local and remote address and state. Addresses in the tables are
hexadecimal in the kernel's byte order (little-endian 32-bit words).
"""

from __future__ import annotations

import ipaddress
import os
from dataclasses import dataclass
from pathlib import Path

LISTEN, ESTABLISHED = "0A", "01"


@dataclass(frozen=True)
class Socket:
    pid: int
    protocol: str  # tcp, tcp6, udp, udp6
    local: tuple[ipaddress.IPv4Address | ipaddress.IPv6Address, int]
    remote: tuple[ipaddress.IPv4Address | ipaddress.IPv6Address, int]
    state: str  # the kernel's state code: 0A listen, 01 established, 07 (udp) unconnected

    @property
    def listening(self) -> bool:
        return self.state == LISTEN or (self.protocol.startswith("udp") and self.remote[1] == 0)

    def __str__(self) -> str:
        return (
            f"pid {self.pid} {self.protocol} {self.local[0]}:{self.local[1]} -> {self.remote[0]}:{self.remote[1]} "
            f"state {self.state}"
        )


def _address(text: str):
    host, port = text.split(":")
    raw = bytes.fromhex(host)
    words = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
    address = ipaddress.ip_address(words)
    if isinstance(address, ipaddress.IPv6Address) and address.ipv4_mapped is not None:
        address = address.ipv4_mapped
    return address, int(port, 16)


def _fds(pid: int) -> list[str]:
    try:
        return [f"/proc/{pid}/fd/{fd}" for fd in os.listdir(f"/proc/{pid}/fd")]
    except (FileNotFoundError, ProcessLookupError):
        return []


def _link(path: str) -> str:
    """What an open file is ('' for one closed meanwhile, as the listing's own)."""
    try:
        return os.readlink(path)
    except (FileNotFoundError, ProcessLookupError):
        return ""


def sockets(pid: int) -> list[Socket]:
    """The process's internet sockets (an empty list once it has gone)."""
    inodes = {target[len("socket:[") : -1] for target in map(_link, _fds(pid)) if target.startswith("socket:[")}
    found = []
    for protocol in ("tcp", "tcp6", "udp", "udp6"):
        try:
            lines = Path(f"/proc/{pid}/net/{protocol}").read_text().splitlines()[1:]
        except FileNotFoundError:
            continue
        for line in lines:
            fields = line.split()
            if fields[9] in inodes:
                found.append(Socket(pid, protocol, _address(fields[1]), _address(fields[2]), fields[3]))
    return found


def children(pid: int) -> list[int]:
    """The process's direct children."""
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except (FileNotFoundError, ProcessLookupError):
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry))
    return out


def beyond_loopback(pids) -> list[Socket]:
    """Every socket of these processes that listens on, or talks to, an address other than loopback."""
    bad = []
    for pid in pids:
        for s in sockets(pid):
            local_ok = s.local[0].is_loopback
            remote_ok = s.listening or s.remote[0].is_loopback
            if not (local_ok and remote_ok):
                bad.append(s)
    return bad
