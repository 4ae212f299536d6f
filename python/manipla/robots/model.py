"""A serial robot read from MJCF or URDF through Pinocchio.

Pinocchio gives forward kinematics and frame Jacobians; this class adds what
the file formats leave out or scatter: the tool frame, joint velocity and
acceleration limits (MJCF ``<custom><numeric name="velocity_limit">``) and
the capsules of the collision model.
"""

from __future__ import annotations

import hashlib
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import RobotModelError

MODELS_DIR = Path(__file__).parent / "models"
SUPPORTED_JOINTS = {
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
    "JointModelPX",
    "JointModelPY",
    "JointModelPZ",
    "JointModelPrismaticUnaligned",
}


@dataclass(frozen=True)
class Capsule:
    """A capsule fixed in one body: segment a→b (body frame), radius."""

    body: str
    a: np.ndarray
    b: np.ndarray
    radius: float


@dataclass(frozen=True)
class JointLimits:
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


@dataclass(frozen=True, eq=False)
class RobotModel:
    """One arm: Pinocchio model, tool frame, limits, collision capsules. Immutable and shared freely: the
    computations' scratch space (Pinocchio's Data) is a `Kinematics` workspace each user makes for
    itself (`kinematics()`, or `workspace.Workspaces` per module), so a planner and its checker never
    share mutable state."""

    model: pin.Model
    tool_frame: str
    limits: JointLimits
    capsules: tuple[Capsule, ...]
    name: str
    source_digest: str | None = None  # SHA-256 of the file it was read from
    tool_id: int = field(init=False)

    def __post_init__(self):
        for joint in self.model.joints[1:]:
            if joint.shortname() not in SUPPORTED_JOINTS:
                raise RobotModelError(
                    f"{self.name}: joint type {joint.shortname()} is not supported (revolute and prismatic joints only)"
                )
        if not self.model.existFrame(self.tool_frame):
            raise RobotModelError(f"{self.name}: no frame named {self.tool_frame!r}")
        object.__setattr__(self, "capsules", tuple(self.capsules))
        object.__setattr__(self, "tool_id", self.model.getFrameId(self.tool_frame))
        for limit in (self.limits.lower, self.limits.upper, self.limits.velocity, self.limits.acceleration):
            limit.setflags(write=False)

    def kinematics(self) -> Kinematics:
        """A fresh workspace for this robot's forward kinematics and Jacobians (its own Pinocchio Data)."""
        return Kinematics(self)

    @classmethod
    def from_file(cls, path: str | Path, tool_frame: str = "tool") -> RobotModel:
        """Load an MJCF (.xml) or URDF (.urdf) robot."""
        path = Path(path)
        if not path.is_file():
            raise RobotModelError(f"robot file not found: {path}")
        try:
            if path.suffix == ".urdf":
                model = pin.buildModelFromUrdf(str(path))
            else:
                model = pin.buildModelFromMJCF(str(path))
        except Exception as exc:  # Pinocchio raises bare RuntimeErrors
            raise RobotModelError(f"{path.name}: cannot be parsed: {exc}") from exc
        velocity, acceleration, capsules = _read_extras(path, model.nq)
        limits = JointLimits(model.lowerPositionLimit.copy(), model.upperPositionLimit.copy(), velocity, acceleration)
        return cls(model, tool_frame, limits, tuple(capsules), path.stem, hashlib.sha256(path.read_bytes()).hexdigest())

    @classmethod
    def shipped(cls, name: str, tool_frame: str = "tool") -> RobotModel:
        """A robot shipped with manipla, e.g. ``irp6_5dof`` or ``irp6_6dof``."""
        path = MODELS_DIR / f"{name}.xml"
        if not path.is_file():
            known = sorted(p.stem for p in MODELS_DIR.glob("*.xml"))
            raise RobotModelError(f"no shipped robot {name!r}; known: {', '.join(known)}")
        return cls.from_file(path, tool_frame)

    def frame_id(self, name: str) -> int:
        """Id of a frame by name, preferring the body frame when a joint shares it."""
        if self.model.existFrame(name, pin.FrameType.BODY):
            return self.model.getFrameId(name, pin.FrameType.BODY)
        if not self.model.existFrame(name):
            raise RobotModelError(f"{self.name}: no frame named {name!r}")
        return self.model.getFrameId(name)

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def joint_names(self) -> list[str]:
        return list(self.model.names[1:])

    @property
    def reach_bound(self) -> float:
        """m: no configuration puts the tool origin farther than this from the base origin (every
        joint's offset from its parent laid end to end, the tool's from its joint, and each
        prismatic joint's full travel) — a quick proof that a target is out of reach."""
        model = self.model
        total = sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in range(1, model.njoints))
        for joint in model.joints[1:]:
            if joint.shortname().startswith(("JointModelP", "JointModelPrismatic")):
                total += max(abs(self.limits.lower[joint.idx_q]), abs(self.limits.upper[joint.idx_q]))
        return total + float(np.linalg.norm(model.frames[self.tool_id].placement.translation))

    def within_limits(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        q = np.asarray(q)
        return bool(np.all(q >= self.limits.lower - tol) and np.all(q <= self.limits.upper + tol))


class Kinematics:
    """One user's workspace for a RobotModel: Pinocchio's Data, written by every call. Not to be shared
    between threads or between a planner and what checks it."""

    def __init__(self, robot: RobotModel):
        self.robot = robot
        self.data = robot.model.createData()

    def forward(self, q: np.ndarray) -> None:
        """Forward kinematics of every frame at q (read them with `frame`)."""
        pin.framesForwardKinematics(self.robot.model, self.data, np.asarray(q, dtype=float))

    def frame(self, frame_id: int) -> np.ndarray:
        """4×4 pose in the robot's base frame of a frame, as the last `forward` left it (a view: copy to keep)."""
        return self.data.oMf[frame_id].homogeneous

    def tool_pose(self, q: np.ndarray) -> np.ndarray:
        """4×4 pose of the tool frame in the robot's base frame."""
        self.forward(q)
        return self.frame(self.robot.tool_id).copy()

    def tool_jacobian(self, q: np.ndarray) -> np.ndarray:
        """6×nq Jacobian of the tool: [linear; angular] in base-frame axes."""
        return pin.computeFrameJacobian(
            self.robot.model, self.data, np.asarray(q, dtype=float), self.robot.tool_id, pin.LOCAL_WORLD_ALIGNED
        ).copy()

    def body_poses(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """4×4 pose of every body that carries a capsule."""
        self.forward(q)
        return {c.body: self.frame(self.robot.frame_id(c.body)).copy() for c in self.robot.capsules}


def _read_extras(path: Path, nq: int):
    """Velocity/acceleration limits and capsules, read from the MJCF itself."""
    velocity = np.full(nq, np.inf)
    acceleration = np.full(nq, np.inf)
    capsules: list[Capsule] = []
    if path.suffix == ".urdf":
        return velocity, acceleration, capsules
    root = ET.parse(path).getroot()
    for numeric in root.iter("numeric"):
        data = np.array([float(x) for x in numeric.get("data", "").split()])
        if numeric.get("name") in ("velocity_limit", "acceleration_limit"):
            if data.shape != (nq,):
                raise RobotModelError(f"{path.name}: {numeric.get('name')} has {data.size} values, expected {nq}")
            (velocity if numeric.get("name") == "velocity_limit" else acceleration)[:] = data
    for body in root.iter("body"):
        for geom in body.findall("geom"):
            if geom.get("type") == "capsule" and (fromto := geom.get("fromto")):
                name, size = body.get("name"), geom.get("size")
                if name is None or size is None:
                    raise RobotModelError(
                        f"{path.name}: a capsule needs a size and a named body (body {name!r}, size {size!r})"
                    )
                ft = np.array([float(x) for x in fromto.split()])
                capsules.append(Capsule(name, ft[:3], ft[3:], float(size.split()[0])))
    return velocity, acceleration, capsules
