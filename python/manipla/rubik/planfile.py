"""The plan file: JSON with the cube, the chosen and reference solutions, the
estimates, every skill step (parameters, control mode, times, joint path)
and the planning statistics. Everything the checker needs is in it, apart
from the cell file it names."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from manipla.skills import ControlMode, SkillPlan, SkillStep

FORMAT = "manipla-rubik-plan"
VERSION = 1


class PlanFileError(ValueError):
    """A file that is not a readable Rubik plan; the message says why."""


def plan_to_dict(plan, cell_file: str | None = None) -> dict:
    return {
        "format": FORMAT, "version": VERSION, "status": plan.status, "reason": plan.reason,
        "cell": plan.cell, "cell_file": cell_file, "facelets": plan.facelets,
        "estimates": {k: (v.to_dict() if v else None) for k, v in
                      (("chosen", plan.chosen), ("shortest", plan.shortest), ("fixed_policy", plan.fixed_policy))},
        "duration": round(plan.skills.duration, 6),
        "steps": [s.to_dict() for s in plan.skills.steps],
        "stats": plan.stats,
    }


def write_plan(plan, path: str | Path, cell_file: str | None = None) -> None:
    Path(path).write_text(json.dumps(plan_to_dict(plan, cell_file), indent=1))


def read_plan(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise PlanFileError(f"plan file not found: {path}")
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise PlanFileError(f"{path.name}: not JSON: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise PlanFileError(f"{path.name}: not a Rubik plan (format must be {FORMAT!r})")
    if data.get("version") != VERSION:
        raise PlanFileError(f"{path.name}: plan format version {data.get('version')!r}, this manipla reads {VERSION}")
    for i, step in enumerate(data.get("steps", [])):
        for key in ("skill", "arm", "params", "control", "start", "duration"):
            if key not in step:
                raise PlanFileError(f"{path.name}: step {i} has no {key!r}")
    return data


def skills_from_dict(data: dict) -> SkillPlan:
    steps = []
    for s in data["steps"]:
        c = s["control"]
        control = ControlMode(c["kind"], c.get("task_frame"), tuple(tuple(a) for a in c.get("axes", ())))
        path = np.array(s["path"], float) if s.get("path") is not None else None
        steps.append(SkillStep(s["skill"], s["arm"], s["params"], control, s["start"], s["duration"],
                               path, s.get("note", "")))
    return SkillPlan(steps)
