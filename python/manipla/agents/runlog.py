"""The run log: every message, behaviour switch, lifecycle change and fault.

Written as JSON lines as it goes (flushed per entry), so a run can be read
and replayed after a crash; also kept in memory for tests and reports.
"""

from __future__ import annotations

import json
from pathlib import Path


class RunLog:
    def __init__(self, path: str | Path | None = None):
        self.entries: list[dict] = []
        self._file = open(path, "w", encoding="utf-8") if path is not None else None

    def write(self, kind: str, t: float, **fields) -> None:
        entry = {"t": round(t, 9), "kind": kind, **fields}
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
