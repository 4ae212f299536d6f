"""The run log: every message, behaviour switch, lifecycle change and fault.

Written as JSON lines as it goes (flushed per entry), so a run can be read
and replayed after a crash; also kept in memory for tests and reports. A
message entry carries the encoded envelope itself (base64, `data`) when it
is at most `payload_limit` bytes, so an agent's inputs can be fed again to
a fresh kernel (see replay); bigger bodies — camera frames — keep only
their `size`, which is what keeps a log small enough to write every period.
"""

from __future__ import annotations

import base64
import json
from dataclasses import dataclass, field
from pathlib import Path

PAYLOAD_LIMIT = 16 * 1024
FRAME_PAYLOAD_LIMIT = 2 * 1024 * 1024  # keeps a camera frame whole (640×480 rgb8 is 0.9 MB): for runs exported
# as MCAP, whose logs grow by the frames


class RunLog:
    """`messages=False` leaves messages out of the in-memory entries (a long simulated run sends
    thousands a second; the file, if any, still has them all)."""

    def __init__(self, path: str | Path | None = None, payload_limit: int = PAYLOAD_LIMIT, messages: bool = True):
        self.entries: list[dict] = []
        self.payload_limit = payload_limit
        self.keep_messages = messages
        self._file = open(path, "w", encoding="utf-8") if path is not None else None

    def write(self, kind: str, t: float, **fields) -> None:
        entry = {"t": round(t, 9), "kind": kind, **fields}
        self.entries.append(entry)
        if self._file is not None:
            self._file.write(json.dumps(entry, sort_keys=True) + "\n")
            self._file.flush()

    def message(self, t: float, sender: str, topic: str, seq: int, type_: str, data: bytes) -> None:
        if not self.keep_messages and self._file is None:
            return
        body = (
            {"data": base64.b64encode(data).decode("ascii")} if len(data) <= self.payload_limit else {"size": len(data)}
        )
        entry = {
            "t": round(t, 9),
            "kind": "message",
            "sender": sender,
            "topic": topic,
            "seq": seq,
            "type": type_,
            **body,
        }
        if self.keep_messages:
            self.entries.append(entry)
        if self._file is not None:
            self._file.write(json.dumps(entry, sort_keys=True) + "\n")
            self._file.flush()

    def of_kind(self, kind: str) -> list[dict]:
        return [e for e in self.entries if e["kind"] == kind]

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


@dataclass
class LogFile:
    """A log read back: its entries, and what could not be read (never an exception)."""

    entries: list[dict]
    problems: list[str] = field(default_factory=list)
    truncated: bool = False  # the last line was cut short: the writer died mid-entry


def read(path: str | Path) -> LogFile:
    """Every entry that parses; a cut-short last line is reported, a bad middle line too."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"run log not found: {path}")
    lines = path.read_text(encoding="utf-8", errors="replace").split("\n")
    ends_cleanly = lines[-1] == ""
    lines = lines[:-1] if ends_cleanly else lines
    log = LogFile([])
    for number, line in enumerate(lines, 1):
        try:
            entry = json.loads(line)
            if not isinstance(entry, dict) or "kind" not in entry or "t" not in entry:
                raise ValueError("not a log entry")
        except ValueError as exc:
            last = number == len(lines)
            log.truncated = log.truncated or last
            what = "truncated (the run was cut short)" if last else f"unreadable ({exc})"
            log.problems.append(f"{path.name} line {number}: {what}: {line[:60]!r}")
            continue
        log.entries.append(entry)
    return log
