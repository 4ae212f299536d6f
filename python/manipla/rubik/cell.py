"""The work cell: two arms, a cube, a table, a camera, from one YAML/JSON file.

Users bring their own arms (a shipped model name or an MJCF/URDF path,
relative to the file) and cube size; every error names the field
(``<dotted.field>: <reason>``). Units are in the field names (docs/formats.md):
lengths in metres (``_m``), angles in degrees (``_deg``), torques in N·m
(``_Nm``); the names before that convention (``size``, ``xyz``, ``jaw_width``,
...) are still read, with a warning. The schema: docs/schemas/rubik-cell.schema.json.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from manipla.inputs.formats import EACH, Alias, check_schema, document_schema, read_document, rename_aliases
from manipla.robots import RobotModel, RobotModelError
from manipla.robots.model import MODELS_DIR
from manipla.robots.transforms import inverse, pose, rpy_matrix

from ..core import InputError

SHIPPED = Path(__file__).parent / "cells" / "irp6_dual.yaml"

_VEC3 = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
_POSE = {
    "type": "object",
    "additionalProperties": False,
    "required": ["xyz_m"],
    "properties": {"xyz_m": _VEC3, "rpy_deg": _VEC3},
}
_POSITIVE = {"type": "number", "exclusiveMinimum": 0}
_GRIPPER_LENGTHS = (
    "jaw_width",
    "finger_length",
    "finger_radius",
    "palm_radius",
    "pregrasp_distance",
    "tip_gap",
    "finger_opening",
)
SCHEMA = {
    "type": "object",
    "additionalProperties": False,
    "required": ["arms", "cube", "table", "gripper"],
    "properties": {
        "name": {"type": "string"},
        "arms": {
            "type": "array",
            "minItems": 2,
            "maxItems": 2,
            "items": {
                "type": "object",
                "additionalProperties": False,
                "required": ["name", "robot", "base"],
                "properties": {
                    "name": {"type": "string", "minLength": 1},
                    "robot": {"type": "string"},
                    "tool_frame": {"type": "string"},
                    "base": _POSE,
                    "home_deg": {"type": "array", "items": {"type": "number"}},
                },
            },
        },
        "cube": {
            "type": "object",
            "additionalProperties": False,
            "required": ["size_m", "handling_point_m", "stand_m"],
            "properties": {
                "size_m": {"type": "number", "minimum": 0.01, "maximum": 0.5},
                "handling_point_m": _VEC3,
                "stand_m": _VEC3,
                "layer_hold_torque_Nm": {"type": "number", "exclusiveMinimum": 0, "maximum": 10},
            },
        },
        "table": {
            "type": "object",
            "additionalProperties": False,
            "required": ["centre_m", "half_extents_m"],
            "properties": {
                "centre_m": _VEC3,
                "half_extents_m": {"type": "array", "items": _POSITIVE, "minItems": 3, "maxItems": 3},
            },
        },
        "camera": {
            "type": "object",
            "additionalProperties": False,
            "required": ["xyz_m", "look_at_m"],
            "properties": {"xyz_m": _VEC3, "look_at_m": _VEC3},
        },
        "gripper": {
            "type": "object",
            "additionalProperties": False,
            "required": [
                f"{k}_m" for k in ("jaw_width", "finger_length", "finger_radius", "palm_radius", "pregrasp_distance")
            ],
            "properties": {f"{k}_m": _POSITIVE for k in _GRIPPER_LENGTHS}
            | {"solo_hold_layers": {"type": "integer", "minimum": 1, "maximum": 2}},
        },
        "clearance_m": {"type": "number", "minimum": 0},
    },
}
# Names before the units were in them: still read, with a warning (docs/formats.md).
ALIASES = (
    Alias(("arms", EACH, "base"), "xyz", "xyz_m"),
    *(Alias(("cube",), k, f"{k}_m") for k in ("size", "handling_point", "stand")),
    *(Alias(("table",), k, f"{k}_m") for k in ("centre", "half_extents")),
    *(Alias(("camera",), k, f"{k}_m") for k in ("xyz", "look_at")),
    *(Alias(("gripper",), k, f"{k}_m") for k in _GRIPPER_LENGTHS),
    Alias((), "clearance", "clearance_m"),
)


def schema_document() -> dict:
    """The cell format's JSON Schema as a stand-alone document (docs/schemas/rubik-cell.schema.json)."""
    return document_schema(
        SCHEMA,
        "manipla Rubik cell",
        "Two 6-DOF arms, a cube, a table, a camera and the grippers (manipla rubik --cell). Units are in "
        "the field names: _m metres, _deg degrees, _Nm newton-metres.",
    )


# The simulated cube's (sim.puzzle_cube), measured: a torque ramped up at 0.02 N·m/s on its U layer,
# the core held, turns the layer 5° at 0.0074 N·m (tests/sim/test_carry.py). A real cube's is not
# measured here; a cell file gives its own.
LAYER_HOLD_TORQUE = 0.0074


class CellError(InputError):
    """A cell file that cannot describe a working cell; the message names the field."""


@dataclass(frozen=True)
class Gripper:
    jaw_width: float
    finger_length: float
    finger_radius: float
    palm_radius: float
    pregrasp_distance: float
    tip_gap: float = 0.003
    finger_opening: float = 0.008  # gap between an open finger and the cube face
    # Layers an arm must grip to hold the cube alone sideways (approach and
    # jaws both horizontal, so the cube's weight turns it about the jaw
    # line). One layer lets the cube pivot in the jaws (each pad touches
    # one cubie), so the default asks for two; 1 allows either. Held from
    # above or below, or with the jaws closing vertically, the weight has
    # no moment about the jaw line and one layer is enough.
    solo_hold_layers: int = 2


@dataclass(frozen=True, eq=False)
class CellArm:
    name: str
    robot: RobotModel
    base: np.ndarray  # ^wT_b
    home: np.ndarray
    robot_file: Path | None = None  # the MJCF/URDF file the robot was read from
    tool_frame: str = "tool"

    def to_base(self, T_world: np.ndarray) -> np.ndarray:
        return inverse(self.base) @ T_world


@dataclass(frozen=True, eq=False)
class Cell:
    name: str
    arms: tuple[CellArm, CellArm]
    cube_size: float
    handling_point: np.ndarray
    stand: np.ndarray
    table_centre: np.ndarray
    table_half: np.ndarray
    camera: np.ndarray  # ^wT_c
    gripper: Gripper
    clearance: float
    # N·m about a layer's axis that turns a free layer ALIGNED_DEG out of line against the cube's
    # own friction and detent: what keeps the layers a one-hand carry does not hold in line (see carry)
    layer_hold_torque: float = LAYER_HOLD_TORQUE
    source: dict = field(default_factory=dict)

    def with_stand(self, position) -> Cell:
        """The same cell with the cube standing at `position` (m, world): where Localize found it,
        which need not be the cell file's stand. Nothing the grasp graph depends on changes."""
        position = np.asarray(position, float)
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            raise ValueError(f"cube position: three finite numbers (m), got {position.tolist()}")
        return dataclasses.replace(self, stand=position)


def load_cell(path: str | Path | None = None) -> Cell:
    """Read a cell file (default: the shipped IRp-6 cell)."""
    path = Path(path) if path is not None else SHIPPED
    data = read_document(path, CellError, "cell file")
    return cell_from_dict(data, path.parent, source=path.name)


def cell_from_dict(data, base_dir: Path = Path("."), source: str = "the cell") -> Cell:
    """The cell `data` describes; its `source` is `data` with the deprecated names replaced."""
    data = rename_aliases(data, ALIASES, CellError, source)
    check_schema(data, SCHEMA, CellError)
    first, second = (_arm(spec, base_dir, i) for i, spec in enumerate(data["arms"]))  # two, by the schema
    arms = (first, second)
    gripper = Gripper(**{k.removesuffix("_m"): v for k, v in data["gripper"].items()})
    _check_gripper(gripper, float(data["cube"]["size_m"]))
    if arms[0].name == arms[1].name:
        raise CellError(f"arms[1].name: both arms are named {arms[0].name!r}")
    cube = data["cube"]
    camera = data.get("camera", {"xyz_m": [0, 0, 2], "look_at_m": cube["handling_point_m"]})
    return Cell(
        name=data.get("name", "cell"),
        arms=arms,
        cube_size=float(cube["size_m"]),
        handling_point=np.array(cube["handling_point_m"], float),
        stand=np.array(cube["stand_m"], float),
        table_centre=np.array(data["table"]["centre_m"], float),
        table_half=np.array(data["table"]["half_extents_m"], float),
        camera=_look_at(np.array(camera["xyz_m"], float), np.array(camera["look_at_m"], float)),
        gripper=gripper,
        clearance=float(data.get("clearance_m", 0.005)),
        layer_hold_torque=float(cube.get("layer_hold_torque_Nm", LAYER_HOLD_TORQUE)),
        source=data,
    )


def _check_gripper(g: Gripper, size: float) -> None:
    """The fingers must reach two layers deep with the palm still outside the cube."""
    if not g.tip_gap < size / 3:
        raise CellError(f"gripper.tip_gap_m: must be below a layer's thickness ({size / 3:.4f} m), got {g.tip_gap}")
    if not g.finger_length > 2 * size / 3 - g.tip_gap:
        raise CellError(
            f"gripper.finger_length_m: must exceed two layers less the tip gap "
            f"({2 * size / 3 - g.tip_gap:.4f} m), got {g.finger_length}"
        )


def _arm(spec: dict, base_dir: Path, index: int) -> CellArm:
    where = f"arms[{index}]"
    name = spec["robot"]
    try:
        candidate = base_dir / name
        tool = spec.get("tool_frame", "tool")
        robot = RobotModel.from_file(candidate, tool) if candidate.suffix else RobotModel.shipped(name, tool)
        robot_file = candidate if candidate.suffix else MODELS_DIR / f"{name}.xml"
    except (RobotModelError, OSError, ValueError) as exc:
        raise CellError(f"{where}.robot: {name!r}: {exc}") from None
    if robot.nq != 6:
        raise CellError(
            f"{where}.robot: the Rubik planner needs 6-DOF arms (wrist roll last); {name} has {robot.nq} joints"
        )
    home = np.radians(spec.get("home_deg", np.degrees((robot.limits.lower + robot.limits.upper) / 2)))
    if home.shape != (robot.nq,) or not robot.within_limits(home):
        raise CellError(f"{where}.home_deg: must be {robot.nq} angles within the joint limits")
    base = pose(spec["base"]["xyz_m"], rpy_matrix(*np.radians(spec["base"].get("rpy_deg", [0, 0, 0]))))
    return CellArm(spec["name"], robot, base, home, robot_file.resolve(), tool)


def _look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Camera pose with z along the line of sight (the optical axis)."""
    z = target - eye
    if np.linalg.norm(z) < 1e-9:
        raise CellError("camera.look_at_m: coincides with camera.xyz_m")
    z /= np.linalg.norm(z)
    x = np.cross([0.0, 1.0, 0.0] if abs(z[1]) < 0.9 else [1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    return pose(eye, np.column_stack([x, np.cross(z, x), z]))
