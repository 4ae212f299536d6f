"""Logging set-up: library code logs to ``logging.getLogger(__name__)``; a command shows it.

A library never prints: it logs, and the program decides where that goes.
The `manipla` command calls `log_to_stderr` so that the notes of the
packages it runs (a library being compiled, real-time settings refused)
reach the user as ``manipla: <message>`` lines on stderr. Without any set-up
Python's last-resort handler still shows warnings.
"""

from __future__ import annotations

import logging
import sys
from typing import TextIO


class _CurrentStderr(logging.StreamHandler):  # type: ignore[type-arg]  # its stream is a property here
    """A handler that writes to whatever sys.stderr is when it writes (a test's capture, say)."""

    def __init__(self) -> None:
        super().__init__()

    @property
    def stream(self) -> TextIO:
        return sys.stderr

    @stream.setter
    def stream(self, _value: object) -> None:
        pass


def log_to_stderr(level: int = logging.INFO) -> None:
    """Show the `manipla` loggers' records at `level` and above on stderr, unless the program has
    configured logging itself (a handler on the root or the manipla logger)."""
    logger = logging.getLogger("manipla")
    if logger.handlers or logging.getLogger().handlers:
        return
    handler = _CurrentStderr()
    handler.setFormatter(logging.Formatter("manipla: %(message)s"))
    logger.addHandler(handler)
    logger.setLevel(level)
