"""Closed-chain scene files (YAML or JSON), validated against a schema.

A scene names the arms (shipped robot or MJCF/URDF file, base pose, grasp
of the object), the object's collision spheres, an optional passive joint,
the obstacles, the start and goal (object poses solved by IK, or joint
vectors), the tracking weights and planner options. See
examples/chain/*.yaml and docs/schemas/chain-scene.schema.json.

Units are in the field names (docs/formats.md): lengths in metres (`_m`),
angles in degrees (`_deg`) or radians (`_rad`), times in seconds (`_s`); the
names before that convention (`xyz`, `radius`, `q`, `margin`, ...) are still
read, with a warning.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from ..inputs.formats import EACH, Alias, check_schema, document_schema, read_document, rename_aliases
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
    "properties": {"xyz_m": VEC3, "rpy_deg": VEC3, "R": {"type": "array", "items": VEC3, "minItems": 3, "maxItems": 3}},
}
SPHERES = {
    "type": "array",
    "items": {
        "type": "object",
        "additionalProperties": False,
        "required": ["from_m", "to_m", "count", "radius_m"],
        "properties": {
            "body": {"type": "string"},
            "from_m": VEC3,
            "to_m": VEC3,
            "count": {"type": "integer", "minimum": 1},
            "radius_m": {"type": "number", "exclusiveMinimum": 0},
        },
    },
}
END = {
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "q_rad": {"type": "array", "items": {"type": "number"}},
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
                            "point_m": VEC3,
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
                                "required": ["centre_m", "half_extents_m"],
                                "properties": {
                                    "name": {"type": "string"},
                                    "centre_m": VEC3,
                                    "rpy_deg": VEC3,
                                    "half_extents_m": {**VEC3, "items": {"type": "number", "exclusiveMinimum": 0}},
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
                                "properties": {"height_m": {"type": "number"}},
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
                "margin_m": {"type": "number", "minimum": 0},
                "smoothness_weight": {"type": "number", "minimum": 0},
                "dense_per_interval": {"type": "integer", "minimum": 2},
                "max_refinements": {"type": "integer", "minimum": 0},
                "compiled": {"type": "boolean"},
                "sampling_time_s": {"type": "number", "minimum": 0, "maximum": 600},
            },
        },
    },
}


# Names before the units were in them: still read, with a warning (docs/formats.md).
_POSES = (("arms", EACH, "base"), ("arms", EACH, "grasp"), ("start", "object"), ("goal", "object"))
_SPHERES = (("arms", EACH, "spheres", EACH), ("object", "spheres", EACH))
ALIASES = (
    *(Alias(place, "xyz", "xyz_m") for place in _POSES),
    *(Alias(place, old, f"{old}_m") for place in _SPHERES for old in ("from", "to", "radius")),
    Alias(("arms", EACH, "passive_joint"), "point", "point_m"),
    Alias(("obstacles", EACH, "box"), "centre", "centre_m"),
    Alias(("obstacles", EACH, "box"), "half_extents", "half_extents_m"),
    Alias(("obstacles", EACH, "floor"), "height", "height_m"),
    Alias(("start",), "q", "q_rad"),
    Alias(("goal",), "q", "q_rad"),
    Alias(("planner",), "margin", "margin_m"),
    Alias(("planner",), "sampling_time", "sampling_time_s"),
)
# the planner section's names -> PlannerOptions' fields
_OPTIONS = {"margin_m": "margin", "sampling_time_s": "sampling_time"}


def schema_document() -> dict:
    """The scene format's JSON Schema as a stand-alone document (docs/schemas/chain-scene.schema.json)."""
    return document_schema(
        SCHEMA,
        "manipla closed-chain scene",
        "Two or more arms carrying one object between a start and a goal (manipla chain plan). "
        "Units are in the field names: _m metres, _deg degrees, _rad radians, _s seconds.",
    )


def _pose(spec: dict | None, where: str) -> np.ndarray:
    spec = spec or {}
    if "R" in spec and "rpy_deg" in spec:
        raise SceneError(f"{where}: give the rotation as R or rpy_deg, not both")
    if "R" in spec:
        R = np.array(spec["R"], dtype=float)
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise SceneError(f"{where}.R: not a rotation matrix: {spec['R']}")
    else:
        R = rpy_matrix(*np.radians(spec.get("rpy_deg", [0, 0, 0])))
    return pose(spec.get("xyz_m", [0, 0, 0]), R)


def _spheres(specs: list[dict], default_body: str | None = None):
    out = []
    for sp in specs:
        for centre, radius in spheres_along(
            np.array(sp["from_m"], float), np.array(sp["to_m"], float), sp["count"], sp["radius_m"]
        ):
            out.append((sp.get("body", default_body), centre, radius))
    return out


def load_scene(path: str | Path) -> tuple[ClosedChainProblem, PlannerOptions, dict]:
    """Read a scene file into a planning problem, planner options and the scene (new field names)."""
    path = Path(path)
    data = read_document(path, SceneError, "scene file")
    return scene_from_dict(data, base_dir=path.parent, source=path.name)


def scene_from_dict(data, base_dir: Path = Path("."), source: str = "the scene"):
    """The planning problem, planner options and the scene (deprecated names replaced) of `data`."""
    data = rename_aliases(data, ALIASES, SceneError, source)
    check_schema(data, SCHEMA, SceneError)
    arms = [_arm(spec, base_dir, i) for i, spec in enumerate(data["arms"])]
    object_spheres = [(c, r) for _, c, r in _spheres(data.get("object", {}).get("spheres", []))]
    obstacles: list[Box | Floor] = []
    for ob in data.get("obstacles", []):
        if "box" in ob:
            b = ob["box"]
            obstacles.append(
                Box(
                    np.array(b["centre_m"], float),
                    np.array(b["half_extents_m"], float),
                    rpy_matrix(*np.radians(b.get("rpy_deg", [0, 0, 0]))),
                    b.get("name", "box"),
                )
            )
        else:
            obstacles.append(Floor(float(ob["floor"].get("height_m", 0.0))))
    mech = Mechanism(arms, object_spheres, obstacles)
    weights = np.array(data.get("weights", [1, 1, 1, 0.25, 0.25, 0.25]), dtype=float)
    q_start = _end(mech, data["start"], "start", weights)
    q_goal = _end(mech, data["goal"], "goal", weights)
    options = PlannerOptions(**{_OPTIONS.get(k, k): v for k, v in data.get("planner", {}).items()})
    return ClosedChainProblem(mech, q_start, q_goal, None, weights), options, data


def _arm(spec: dict, base_dir: Path, index: int) -> Arm:
    where = f"arms[{index}]"
    name = spec["robot"]
    try:
        robot = RobotModel.from_file(base_dir / name) if name.endswith((".xml", ".urdf")) else RobotModel.shipped(name)
    except RobotModelError as exc:
        raise SceneError(f"{where}.robot: {exc}") from None
    spheres = _spheres(spec["spheres"]) if "spheres" in spec else capsule_spheres(robot)
    for k, (body, _, _) in enumerate(spheres):
        if body is None or not robot.model.existFrame(body, pin.FrameType.BODY):
            place = f"{where}.spheres" if "spheres" not in spec else f"{where}.spheres[{_sphere_entry(spec, k)}].body"
            raise SceneError(f"{place}: {body!r} is not a body of {robot.name}")
    passive = None
    if "passive_joint" in spec:
        pj = spec["passive_joint"]
        axis = np.array(pj["axis"], float)
        if np.linalg.norm(axis) < 1e-9:
            raise SceneError(f"{where}.passive_joint.axis: must not be zero")
        lo, hi = np.radians(pj.get("limits_deg", [-180, 180]))
        passive = PassiveJoint(
            pj.get("name", "passive"),
            axis / np.linalg.norm(axis),
            np.array(pj.get("point_m", [0, 0, 0]), float),
            float(lo),
            float(hi),
        )
    return Arm(
        robot, _pose(spec.get("base"), f"{where}.base"), _pose(spec["grasp"], f"{where}.grasp"), passive, spheres
    )


def _sphere_entry(spec: dict, k: int) -> int:
    """Which entry of an arm's spheres list made its k-th sphere."""
    for j, sp in enumerate(spec["spheres"]):
        if k < sp["count"]:
            return j
        k -= sp["count"]
    return len(spec["spheres"]) - 1


def _end(mech: Mechanism, spec: dict, which: str, weights: np.ndarray) -> np.ndarray:
    """Joint vector of the start or goal: given, or IK of the object pose."""
    if "q_rad" in spec or "q_deg" in spec:
        given = "q_rad" if "q_rad" in spec else "q_deg"
        q = np.array(spec["q_rad"] if "q_rad" in spec else np.radians(spec["q_deg"]), dtype=float)
        if q.shape != (mech.nq,):
            raise SceneError(f"{which}.{given}: expected {mech.nq} joint values, got {q.size}")
        return q
    if "object" not in spec:
        raise SceneError(f"{which}: give q_rad, q_deg or an object pose")
    target = _pose(spec["object"], f"{which}.object")
    guess = np.radians(spec["guess_deg"]) if "guess_deg" in spec else (mech.lower + mech.upper) / 2
    if np.shape(guess) != (mech.nq,):
        raise SceneError(f"{which}.guess_deg: needs {mech.nq} values")
    guess = np.clip(guess, mech.lower, mech.upper)
    Q, err = reach_poses(mech, [target], guess[None, :], np.ones(6), iterations=100)
    if err[0] > 1e-8 or np.linalg.norm(mech.closure(Q[0])) > 1e-9:
        raise SceneError(
            f"{which}.object: the object pose cannot be reached from the guess "
            f"(pose error {err[0]:.2e}); adjust guess_deg or the pose"
        )
    return Q[0]
