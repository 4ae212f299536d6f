"""Keeping idle CPUs quick to wake while a system runs.

An idle CPU drops into a power-saving state, and leaving it when a message
arrives costs tens to hundreds of microseconds (more in a virtual machine,
where the halt goes through the hypervisor). Every hop of a message between
processes pays that wake-up, so it dominates a loopback round trip. Linux's
PM QoS interface lets a process ask that no CPU use a state slower to leave
than N µs, for as long as it keeps /dev/cpu_dma_latency open with N written
to it — what cyclictest and real-time controllers do. The request is
system-wide and ends when the file is closed (or the process dies); the
price is power, since idle CPUs then poll instead of halting.
"""

from __future__ import annotations

import logging
import os
import struct
from pathlib import Path

log = logging.getLogger(__name__)

DEVICE = Path("/dev/cpu_dma_latency")
MAX_US = 2**31 - 1  # the kernel reads a signed 32-bit value


def check(microseconds) -> int:
    """The value if it can be requested; else a ValueError that says what can."""
    if isinstance(microseconds, bool) or not isinstance(microseconds, int) or not 0 <= microseconds <= MAX_US:
        raise ValueError(
            f"wake latency must be a whole number of microseconds from 0 to {MAX_US}, got {microseconds!r}"
        )
    return microseconds


class WakeLatency:
    """A context that holds the CPUs' wake-up latency at most `microseconds`.

    `status` says what happened: held, or why not (no permission, no such
    interface); where the kernel refuses, the system runs as before.
    """

    def __init__(self, microseconds: int = 0, device: Path = DEVICE):
        self.microseconds, self.device = check(microseconds), Path(device)
        self.status = "not held"
        self._fd: int | None = None

    def __enter__(self) -> WakeLatency:
        request = struct.pack("i", self.microseconds)
        try:
            self._fd = os.open(self.device, os.O_WRONLY)
            os.write(self._fd, request)
        except OSError as exc:
            if self._fd is not None:
                os.close(self._fd)
                self._fd = None
            self.status = f"not held ({self.device}: {exc.strerror or exc})"
            log.warning("wake latency: %s", self.status)
            return self
        self.status = f"held at {self.microseconds} µs"
        return self

    def __exit__(self, *exc_info) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    @property
    def held(self) -> bool:
        return self._fd is not None


def current(device: Path = DEVICE) -> int | None:
    """The kernel's effective wake-latency limit in µs, or None where it cannot be read."""
    try:
        return struct.unpack("i", Path(device).read_bytes()[:4])[0]
    except (OSError, struct.error):
        return None
