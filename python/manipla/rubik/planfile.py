"""The plan file: JSON with the cube, the chosen and reference solutions, the
estimates, every skill step (parameters, control mode, times, joint path)
and the planning statistics. Everything the checker needs is in it, apart
from the cell file it names."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import numpy as np

from manipla.skills import ControlMode, SkillPlan, SkillStep

from ..core import InputError
from .params import params_from_dict

FORMAT = "manipla-rubik-plan"
VERSION = 1


_GRASP = {
    "type": "object",
    "additionalProperties": False,
    "required": ["face", "roll", "depth"],
    "properties": {"face": {"enum": list("URFDLB")}, "roll": {"enum": [0, 1, 2, 3]}, "depth": {"enum": [1, 2]}},
}
_PARAMS = {
    "Localize": {
        "properties": {"cube_position_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}}
    },
    "Reach": {"required": ["grasp"], "properties": {"grasp": {"anyOf": [{"type": "null"}, _GRASP]}}},
    "Grasp": {"required": ["grasp"], "properties": {"grasp": _GRASP}},
    "Turn": {
        "required": ["face", "quarters"],
        "properties": {
            "face": {"enum": list("URFDLB")},
            "quarters": {"enum": [-2, -1, 1, 2]},
            "move": {"type": "string"},
        },
    },
    "Hold": {"required": ["face"], "properties": {"face": {"enum": list("URFDLB")}}},
    "Transfer": {
        "required": ["orientation", "place"],
        "properties": {
            "orientation": {"type": "integer", "minimum": 0, "maximum": 23},
            "place": {"enum": ["stand", "hands"]},
        },
    },
}
_STEP = {
    "type": "object",
    "required": ["skill", "arm", "params", "control", "start", "duration"],
    "properties": {
        "skill": {"type": "string"},
        "arm": {"enum": [None, 0, 1]},
        "params": {"type": "object"},
        "control": {"type": "object", "required": ["kind"]},
        "start": {"type": "number", "minimum": 0},
        "duration": {"type": "number", "minimum": 0},
        "path": {
            "anyOf": [
                {"type": "null"},
                {
                    "type": "array",
                    "minItems": 1,
                    "items": {"type": "array", "minItems": 1, "items": {"type": "number"}},
                },
            ]
        },
        "note": {"type": "string"},
    },
    "allOf": [
        {"if": {"properties": {"skill": {"const": k}}}, "then": {"properties": {"params": v}}}
        for k, v in _PARAMS.items()
    ]
    + [
        {
            "if": {"properties": {"skill": {"not": {"const": "Localize"}}}},
            "then": {"properties": {"arm": {"enum": [0, 1]}}},
        }
    ],
}
SCHEMA = {
    "type": "object",
    "required": ["format", "version", "status", "facelets", "steps", "estimates"],
    "properties": {
        "facelets": {"type": "string"},
        "steps": {"type": "array", "items": _STEP},
        "estimates": {"type": "object"},
        "stats": {"type": "object"},
        "cell_file": {"type": ["string", "null"]},
    },
}


class PlanFileError(InputError):
    """A file that is not a readable Rubik plan; the message says why."""


def plan_to_dict(plan, cell_file: str | None = None) -> dict:
    return {
        "format": FORMAT,
        "version": VERSION,
        "status": plan.status,
        "reason": plan.reason,
        "cell": plan.cell,
        "cell_file": cell_file,
        "facelets": plan.facelets,
        "estimates": {
            k: (v.to_dict() if v else None)
            for k, v in (("chosen", plan.chosen), ("shortest", plan.shortest), ("fixed_policy", plan.fixed_policy))
        },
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
    try:
        jsonschema.validate(data, SCHEMA)
    except jsonschema.ValidationError as exc:
        where = "/".join(map(str, exc.absolute_path)) or "(top level)"
        raise PlanFileError(f"{path.name}: invalid at {where}: {exc.message}") from None
    return data


def planned_cube_position(data: dict) -> list[float] | None:
    """Where the plan expects the cube's centre on the stand (m, world), from its Localize step;
    None for a plan that does not say (then the cell file's stand)."""
    look = next((s for s in data["steps"] if s["skill"] == "Localize"), None)
    return None if look is None else look["params"].get("cube_position_m")


def plan_cell(data: dict, cell):
    """`cell` with the cube where the plan expects it: what the executive and the checker judge the plan in."""
    position = planned_cube_position(data)
    return cell if position is None else cell.with_stand(position)


def skills_from_dict(data: dict) -> SkillPlan:
    steps = []
    for s in data["steps"]:
        c = s["control"]
        control = ControlMode(c["kind"], c.get("task_frame"), tuple(tuple(a) for a in c.get("axes", ())))
        path = np.array(s["path"], float) if s.get("path") is not None else None
        steps.append(
            SkillStep(
                s["skill"],
                s["arm"],
                params_from_dict(s["skill"], s["params"]),
                control,
                s["start"],
                s["duration"],
                path,
                s.get("note", ""),
            )
        )
    return SkillPlan(steps)
