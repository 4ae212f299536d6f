"""A timed skill plan: steps with parameters, control mode, motion and times."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .control import ControlMode


class SkillParams(Protocol):
    """A skill's parameters: a typed struct per skill (a domain defines them), written to a plan file
    as the JSON object `to_dict` gives."""

    def to_dict(self) -> dict[str, Any]: ...


@dataclass(frozen=True)
class RawParams:
    """Parameters as a plan file has them, for a step whose skill the domain does not know, or whose
    values do not make the skill's struct (a key missing): the replay names what is wrong."""

    values: Mapping[str, Any]

    def to_dict(self) -> dict[str, Any]:
        return dict(self.values)


@dataclass
class SkillStep:
    skill: str
    arm: int | None  # the acting arm (None: no arm, e.g. Localize)
    params: SkillParams
    control: ControlMode
    start: float = 0.0
    duration: float = 0.0
    path: np.ndarray | None = None  # joint waypoints of the acting arm, if it moves
    note: str = ""

    @property
    def end(self) -> float:
        return self.start + self.duration

    def to_dict(self) -> dict:
        out = {
            "skill": self.skill,
            "arm": self.arm,
            "params": self.params.to_dict(),
            "control": self.control.to_dict(),
            "start": round(self.start, 6),
            "duration": round(self.duration, 6),
        }
        if self.path is not None:
            out["path"] = np.round(self.path, 12).tolist()
        if self.note:
            out["note"] = self.note
        return out


@dataclass
class SkillPlan:
    steps: list[SkillStep] = field(default_factory=list)

    @property
    def duration(self) -> float:
        return max((s.end for s in self.steps), default=0.0)

    def branches(self) -> list[list[int]]:
        """Groups of steps that run at once (overlapping times, different arms)."""
        groups: list[list[int]] = []
        for i, s in enumerate(self.steps):
            if groups and any(
                self.steps[j].arm != s.arm and s.start < self.steps[j].end - 1e-9 and self.steps[j].start < s.end - 1e-9
                for j in groups[-1]
            ):
                groups[-1].append(i)
            else:
                groups.append([i])
        return [g for g in groups if len(g) > 1]
