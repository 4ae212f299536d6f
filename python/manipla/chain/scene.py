"""Closed-chain scene files (YAML or JSON), validated against a schema.

A scene names the arms (shipped robot or MJCF/URDF file, base pose, grasp
of the object), the object's collision spheres, an optional passive joint,
the obstacles, the start and goal (object poses solved by IK, or joint
vectors), the tracking weights and planner options. See
examples/chain/*.yaml.
"""

from __future__ import annotations

from pathlib import Path

import jsonschema
import pinocchio as pin
import numpy as np
import yaml

from ..inputs import first_non_finite
from ..robots.errors import RobotModelError, SceneError
from ..robots.model import RobotModel
from ..robots.transforms import pose, rpy_matrix
from .initial import reach_poses
from .mechanism import Arm, Box, Floor, Mechanism, PassiveJoint, capsule_spheres, spheres_along
from .planner import ClosedChainProblem, PlannerOptions

VEC3 = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
POSE = {
    "type": "object",
    "additionalProperties": False,
    "properties": {"xyz": VEC3, "rpy_deg": VEC3, "R": {"type": "array", "items": VEC3, "minItems": 3, "maxItems": 3}},
}
SPHERES = {
    "type": "array",
    "items": {
        "type": "object",
        "additionalProperties": False,
        "required": ["from", "to", "count", "radius"],
        "properties": {
            "body": {"type": "string"},
            "from": VEC3,
            "to": VEC3,
            "count": {"type": "integer", "minimum": 1},
            "radius": {"type": "number", "exclusiveMinimum": 0},
        },
    },
}
END = {
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "q": {"type": "array", "items": {"type": "number"}},
        "q_deg": {"type": "array", "items": {"type": "number"}},
        "object": POSE,
        "guess_deg": {"type": "array", "items": {"type": "number"}},
    },
}
SCHEMA = {
    "type": "object",
    "additionalProperties": False,
    "required": ["arms", "start", "goal"],
    "properties": {
        "name": {"type": "string"},
        "description": {"type": "string"},
        "arms": {
            "type": "array",
            "minItems": 2,
            "items": {
                "type": "object",
                "additionalProperties": False,
                "required": ["robot", "grasp"],
                "properties": {
                    "name": {"type": "string"},
                    "robot": {"type": "string"},
                    "base": POSE,
                    "grasp": POSE,
                    "spheres": SPHERES,
                    "passive_joint": {
                        "type": "object",
                        "additionalProperties": False,
                        "required": ["axis"],
                        "properties": {
                            "name": {"type": "string"},
                            "axis": VEC3,
                            "point": VEC3,
                            "limits_deg": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
                        },
                    },
                },
            },
        },
        "object": {
            "type": "object",
            "additionalProperties": False,
            "properties": {"name": {"type": "string"}, "spheres": SPHERES},
        },
        "obstacles": {
            "type": "array",
            "items": {
                "oneOf": [
                    {
                        "type": "object",
                        "additionalProperties": False,
                        "required": ["box"],
                        "properties": {
                            "box": {
                                "type": "object",
                                "additionalProperties": False,
                                "required": ["centre", "half_extents"],
                                "properties": {
                                    "name": {"type": "string"},
                                    "centre": VEC3,
                                    "rpy_deg": VEC3,
                                    "half_extents": {**VEC3, "items": {"type": "number", "exclusiveMinimum": 0}},
                                },
                            }
                        },
                    },
                    {
                        "type": "object",
                        "additionalProperties": False,
                        "required": ["floor"],
                        "properties": {
                            "floor": {
                                "type": "object",
                                "additionalProperties": False,
                                "properties": {"height": {"type": "number"}},
                            }
                        },
                    },
                ]
            },
        },
        "start": END,
        "goal": END,
        "weights": {"type": "array", "items": {"type": "number", "minimum": 0}, "minItems": 6, "maxItems": 6},
        "planner": {
            "type": "object",
            "additionalProperties": False,
            "properties": {
                "intervals": {"type": "integer", "minimum": 2, "maximum": 400},
                "margin": {"type": "number", "minimum": 0},
                "smoothness_weight": {"type": "number", "minimum": 0},
                "dense_per_interval": {"type": "integer", "minimum": 2},
                "max_refinements": {"type": "integer", "minimum": 0},
                "compiled": {"type": "boolean"},
                "sampling_time": {"type": "number", "minimum": 0, "maximum": 600},
            },
        },
    },
}


def _pose(spec: dict | None) -> np.ndarray:
    spec = spec or {}
    if "R" in spec and "rpy_deg" in spec:
        raise SceneError("give a pose's rotation as R or rpy_deg, not both")
    if "R" in spec:
        R = np.array(spec["R"], dtype=float)
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise SceneError(f"R is not a rotation matrix: {spec['R']}")
    else:
        R = rpy_matrix(*np.radians(spec.get("rpy_deg", [0, 0, 0])))
    return pose(spec.get("xyz", [0, 0, 0]), R)


def _spheres(specs: list[dict], default_body: str | None = None):
    out = []
    for sp in specs:
        for centre, radius in spheres_along(
            np.array(sp["from"], float), np.array(sp["to"], float), sp["count"], sp["radius"]
        ):
            out.append((sp.get("body", default_body), centre, radius))
    return out


def load_scene(path: str | Path) -> tuple[ClosedChainProblem, PlannerOptions, dict]:
    """Read a scene file into a planning problem and planner options."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"scene file not found: {path}")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise SceneError(f"{path.name}: not a text file (UTF-8)") from None
    except yaml.YAMLError as exc:
        raise SceneError(f"{path.name}: not valid YAML/JSON: {exc}") from exc
    return scene_from_dict(data, base_dir=path.parent)


def scene_from_dict(data, base_dir: Path = Path(".")):
    bad = first_non_finite(data)
    if bad is not None:
        raise SceneError(f"scene is invalid at {bad[0]}: {bad[1]} is not a finite number")
    try:
        jsonschema.validate(data, SCHEMA)
    except jsonschema.ValidationError as exc:
        where = "/".join(str(p) for p in exc.absolute_path) or "(top level)"
        raise SceneError(f"scene is invalid at {where}: {exc.message}") from None
    arms = [_arm(spec, base_dir) for spec in data["arms"]]
    object_spheres = [(c, r) for _, c, r in _spheres(data.get("object", {}).get("spheres", []))]
    obstacles: list[Box | Floor] = []
    for ob in data.get("obstacles", []):
        if "box" in ob:
            b = ob["box"]
            obstacles.append(
                Box(
                    np.array(b["centre"], float),
                    np.array(b["half_extents"], float),
                    rpy_matrix(*np.radians(b.get("rpy_deg", [0, 0, 0]))),
                    b.get("name", "box"),
                )
            )
        else:
            obstacles.append(Floor(float(ob["floor"].get("height", 0.0))))
    mech = Mechanism(arms, object_spheres, obstacles)
    weights = np.array(data.get("weights", [1, 1, 1, 0.25, 0.25, 0.25]), dtype=float)
    q_start = _end(mech, data["start"], "start", weights)
    q_goal = _end(mech, data["goal"], "goal", weights)
    options = PlannerOptions(**data.get("planner", {}))
    return ClosedChainProblem(mech, q_start, q_goal, None, weights), options, data


def _arm(spec: dict, base_dir: Path) -> Arm:
    name = spec["robot"]
    try:
        robot = RobotModel.from_file(base_dir / name) if name.endswith((".xml", ".urdf")) else RobotModel.shipped(name)
    except RobotModelError as exc:
        raise SceneError(f"arm {spec.get('name', name)}: {exc}") from None
    spheres = _spheres(spec["spheres"]) if "spheres" in spec else capsule_spheres(robot)
    for body, _, _ in spheres:
        if body is None or not robot.model.existFrame(body, pin.FrameType.BODY):
            raise SceneError(f"arm {spec.get('name', name)}: sphere body {body!r} is not a body of {robot.name}")
    passive = None
    if "passive_joint" in spec:
        pj = spec["passive_joint"]
        axis = np.array(pj["axis"], float)
        if np.linalg.norm(axis) < 1e-9:
            raise SceneError("passive joint axis must not be zero")
        lo, hi = np.radians(pj.get("limits_deg", [-180, 180]))
        passive = PassiveJoint(
            pj.get("name", "passive"),
            axis / np.linalg.norm(axis),
            np.array(pj.get("point", [0, 0, 0]), float),
            float(lo),
            float(hi),
        )
    return Arm(robot, _pose(spec.get("base")), _pose(spec["grasp"]), passive, spheres)


def _end(mech: Mechanism, spec: dict, which: str, weights: np.ndarray) -> np.ndarray:
    """Joint vector of the start or goal: given, or IK of the object pose."""
    if "q" in spec or "q_deg" in spec:
        q = np.array(spec["q"] if "q" in spec else np.radians(spec["q_deg"]), dtype=float)
        if q.shape != (mech.nq,):
            raise SceneError(f"{which}: expected {mech.nq} joint values, got {q.size}")
        return q
    if "object" not in spec:
        raise SceneError(f"{which}: give q, q_deg or an object pose")
    target = _pose(spec["object"])
    guess = np.radians(spec["guess_deg"]) if "guess_deg" in spec else (mech.lower + mech.upper) / 2
    if np.shape(guess) != (mech.nq,):
        raise SceneError(f"{which}: guess_deg needs {mech.nq} values")
    guess = np.clip(guess, mech.lower, mech.upper)
    Q, err = reach_poses(mech, [target], guess[None, :], np.ones(6), iterations=100)
    if err[0] > 1e-8 or np.linalg.norm(mech.closure(Q[0])) > 1e-9:
        raise SceneError(
            f"{which}: the object pose cannot be reached from the guess "
            f"(pose error {err[0]:.2e}); adjust guess_deg or the pose"
        )
    return Q[0]
