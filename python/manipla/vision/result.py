"""What Localize reports: a typed result that never passes a doubtful reading off as a state."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import Status as CoreStatus


class Status(CoreStatus):
    OK = "ok"  # a legal state, every sticker confidently read
    LOW_CONFIDENCE = "low_confidence"  # a legal state, but some stickers are doubtful
    INVALID = "invalid"  # the reading is no legal cube state
    NOT_FOUND = "not_found"  # some face was not found in its view

    @classmethod
    def successes(cls) -> frozenset[CoreStatus]:
        return frozenset({cls.OK})  # only a confident reading is a state to act on


@dataclass(frozen=True)
class LocalizeResult:
    """`facelets` is the reading (URFDLB letters, faces named as the cube stands) or None when not
    found; only an OK result is a state to act on. `confidence` is each sticker's margin (ΔE),
    `doubtful` the facelets under the threshold, `pose` the cube's ^wT_o (rotation nearest the
    world axes) or None.
    A not-accepted reading after several looks (`looks`) is the one from their average."""

    status: Status
    reason: str
    facelets: str | None
    confidence: tuple[float, ...]
    doubtful: tuple[int, ...]
    pose: np.ndarray | None
    faces_seen: dict[str, str]  # face: the view that read it
    looks: int = 1  # how many times the cameras looked

    @property
    def accepted(self) -> bool:
        return self.status.ok

    def to_dict(self) -> dict:
        return {
            "status": self.status.value,
            "reason": self.reason,
            "facelets": self.facelets,
            "confidence": [round(c, 2) for c in self.confidence],
            "doubtful": list(self.doubtful),
            "pose": None if self.pose is None else np.round(self.pose, 6).tolist(),
            "faces_seen": self.faces_seen,
            "looks": self.looks,
        }
