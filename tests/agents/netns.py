"""Network namespaces a test makes for itself (Linux; util-linux's unshare and nsenter, iproute2).

A namespace lives as long as the process that holds it (`Namespace`). Tests
open non-loopback addresses only inside such namespaces, never on this
host's own interfaces.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path


def own_namespace(*command: str) -> list[str]:
    """The command in a new network namespace whose only interface, loopback, is up."""
    return ["unshare", "--net", "sh", "-c", 'ip link set lo up && exec "$@"', "sh", *command]


def namespaces_allowed() -> str | None:
    """None where this process may make network namespaces, else why not."""
    if any(shutil.which(tool) is None for tool in ("unshare", "nsenter", "ip")):
        return "unshare, nsenter or ip (util-linux, iproute2) is not installed"
    probe = subprocess.run(own_namespace("true"), capture_output=True, text=True)
    return None if probe.returncode == 0 else f"no permission for a network namespace: {probe.stderr.strip()}"


class Namespace:
    """A network namespace of its own, held by a sleeping process until close()."""

    def __init__(self):
        self._holder = subprocess.Popen(own_namespace("sleep", "600"))
        deadline = time.time() + 10
        while Path(f"/proc/{self._holder.pid}/comm").read_text() != "sleep\n":  # loopback is up
            assert self._holder.poll() is None and time.time() < deadline, "the namespace's holder did not start"
            time.sleep(0.01)
        # never configure this host's own namespace by mistake
        assert os.readlink(f"/proc/{self._holder.pid}/ns/net") != os.readlink("/proc/self/ns/net")

    def inside(self, *command: str) -> list[str]:
        """The command run in this namespace."""
        return ["nsenter", "--target", str(self._holder.pid), "--net", *command]

    def run(self, *command: str) -> None:
        subprocess.run(self.inside(*command), check=True, capture_output=True)

    def link(self, other: Namespace, mine: str, theirs: str) -> None:
        """A virtual cable between the two: veth0 here with address `mine`, veth1 there with
        `theirs` (both CIDR, e.g. 10.99.0.1/24), both up."""
        self.run("ip", "link", "add", "veth0", "type", "veth", "peer", "name", "veth1", "netns", str(other._holder.pid))
        for side, device, address in ((self, "veth0", mine), (other, "veth1", theirs)):
            side.run("ip", "addr", "add", address, "dev", device)
            side.run("ip", "link", "set", device, "up")

    def close(self) -> None:
        self._holder.kill()
        self._holder.wait()
