"""The arms' link frames for an MCAP export, from the logged joint states and the system file.

A run log holds joints, not poses. The system file it starts with says
which robot each EDP drives and where its base stands: an arm of the
`world` section (robot, base_m, yaw_deg about z; a log from before, base and yaw), or the EDP's own
one-arm world (its `robot` argument, base at the origin). From those, each
joint state becomes a `foxglove.FrameTransforms` message: `world` →
`<edp>/base` → each of the robot's bodies and its tool frame, by the
robot's forward kinematics (Pinocchio, a workspace of its own), which
Foxglove's 3D panel draws as a frame tree.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..robots import RobotModel, RobotModelError
from .systemfile import normalise

ROBOT = "irp6_5dof"  # what mujoco_edp and the world assume when a spec names none
_time = {
    "type": "object",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
    },
}
_xyz = {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"}}
FRAME_TRANSFORMS_SCHEMA = {
    "title": "foxglove.FrameTransforms",
    "description": "An array of FrameTransform messages",
    "type": "object",
    "properties": {
        "transforms": {
            "type": "array",
            "items": {
                "title": "foxglove.FrameTransform",
                "type": "object",
                "properties": {
                    "timestamp": _time,
                    "parent_frame_id": {"type": "string"},
                    "child_frame_id": {"type": "string"},
                    "translation": _xyz,
                    "rotation": {"type": "object", "properties": {k: {"type": "number"} for k in "xyzw"}},
                },
            },
        }
    },
}


class ArmFrames:
    """One EDP's robot and base pose: its link frames at a joint state."""

    def __init__(self, name: str, robot: RobotModel, base: np.ndarray):
        self.name, self.robot, self.base = name, robot, base
        self._data = robot.model.createData()
        self._frames = [
            (f.name, i)
            for i, f in enumerate(robot.model.frames)
            if f.type == pin.FrameType.BODY or f.name == robot.tool_frame
        ]

    def transforms(self, q, stamp_ns: int) -> list[dict] | None:
        """The FrameTransforms' transforms at joints q, or None when q is not this robot's."""
        q = np.asarray(q, float)
        if q.shape != (self.robot.nq,):
            return None
        pin.framesForwardKinematics(self.robot.model, self._data, q)
        base = f"{self.name}/base"
        out = [_transform(stamp_ns, "world", base, self.base)]
        out += [
            _transform(stamp_ns, base, f"{self.name}/{name}", self._data.oMf[i].homogeneous) for name, i in self._frames
        ]
        return out


def arms_of(system: dict | None) -> dict[str, ArmFrames]:
    """Every EDP of the system whose robot can be loaded: name ↦ its frames."""
    if not system:
        return {}
    system = normalise(system, "the logged system")
    specs = {a["name"]: a for a in (system.get("world") or {}).get("arms", [])}
    for agent in system.get("agents", []):
        if agent.get("role") == "EDP" and agent["name"] not in specs:
            specs[agent["name"]] = {"robot": agent.get("args", {}).get("robot", ROBOT)}
    arms = {}
    for name, spec in specs.items():
        try:
            robot = RobotModel.shipped(spec.get("robot", ROBOT))
        except (RobotModelError, OSError, ValueError):
            continue  # a robot file of the user's own: no frames for it
        arms[name] = ArmFrames(name, robot, _base(spec))
    return arms


def _base(spec: dict) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = spec.get("base_m", [0.0, 0.0, 0.0])
    yaw = np.radians(float(spec.get("yaw_deg", 0.0)))
    pose[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    return pose


def _transform(stamp_ns: int, parent: str, child: str, T: np.ndarray) -> dict:
    x, y, z, w = pin.Quaternion(np.asarray(T[:3, :3])).coeffs()
    return {
        "timestamp": {"sec": stamp_ns // 10**9, "nsec": stamp_ns % 10**9},
        "parent_frame_id": parent,
        "child_frame_id": child,
        "translation": dict(zip("xyz", map(float, T[:3, 3]))),
        "rotation": {"x": float(x), "y": float(y), "z": float(z), "w": float(w)},
    }
