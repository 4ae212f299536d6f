"""Every way each arm can hold the cube at the handling point, solved once per cell.

The cube is only ever held axis-aligned at the handling point, so a gripper
holding it has one of few poses: approach along one of the 6 world axis
directions, jaws along one of the 4 axes perpendicular to it, one or two
layers deep. Each such pose, with each distinct inverse-kinematics branch,
is a *posture*: at most 6·4·2·branches per arm, whatever the cube's state.
All grasp-state planning is table look-ups into these postures: their
joint vectors, the retreated (pre-grasp) joint vectors, which pairs of
postures of the two arms can coexist, and the wrist-roll sign that maps a
layer turn to a joint motion.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..robots import Workspaces
from .cell import Cell, CellArm, CellError
from .collision import arm_capsules, arm_clearance, holding_pair_clearance
from .grasps import Grasp, compatible
from .ik import solve_ik
from .orientation import NORMALS, face_towards

_KINEMATICS = Workspaces()  # the posture search's own kinematics workspaces

AXES = [np.array(v) for v in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))]
BRANCH_TOL = 1e-3


@dataclass(frozen=True)
class Posture:
    """One arm holding (or about to hold) the cube in one world pose."""

    arm: int
    approach: int  # index into AXES: tool z in the world
    jaw: int  # index into AXES: tool x (jaw closing axis) in the world
    depth: int  # layers held
    branch: int  # IK branch (same q1..q5 family across jaw rolls)
    q: np.ndarray
    pregrasp: np.ndarray

    def grasp(self, R: np.ndarray) -> Grasp:
        """The grasp this posture makes on a cube held with orientation R."""
        face = face_towards(R, -AXES[self.approach])
        for roll in range(4):
            g = Grasp(face, roll, self.depth)
            if np.array_equal(R @ g.jaw_axis(), AXES[self.jaw]):
                return g
        raise AssertionError("jaw axis not perpendicular to the approach")


@dataclass(eq=False)
class PostureTable:
    cell: Cell
    postures: list[Posture]
    by_key: dict = field(default_factory=dict)  # (arm, approach, jaw, depth) -> [posture ids]
    pair_ok: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), bool))  # both-holding coexistence,
    # ids × ids (set once built)
    roll_sign: tuple[float, float] = (1.0, 1.0)  # dq6 per radian of tool rotation about +z

    def lookup(self, arm: int, R: np.ndarray, grasp: Grasp) -> list[int]:
        """Posture ids with which arm can make `grasp` on a cube of orientation R."""
        return self._lookup(arm, R.tobytes(), grasp)

    @lru_cache(maxsize=None)
    def _lookup(self, arm: int, R_bytes: bytes, grasp: Grasp) -> list[int]:
        R = np.frombuffer(R_bytes, dtype=int).reshape(3, 3)
        approach = _axis_index(-(R @ NORMALS[grasp.face]))
        jaw = _axis_index(R @ grasp.jaw_axis())
        return self.by_key.get((arm, approach, jaw, grasp.depth), [])

    __hash__ = object.__hash__


def _axis_index(v: np.ndarray) -> int:
    for i, a in enumerate(AXES):
        if np.array_equal(a, np.rint(v).astype(int)):
            return i
    raise ValueError(f"{v} is not an axis direction")


def tool_target(
    cell: Cell,
    approach: np.ndarray,
    jaw: np.ndarray,
    depth: int,
    retreat: float = 0.0,
    centre: np.ndarray | None = None,
):
    """World pose of the tool (palm) frame for a posture, optionally retreated.

    The fingertips stop tip_gap short of the boundary of the gripped layers,
    so a turning layer's fingers never touch the other gripper's."""
    s, L = cell.cube_size, cell.gripper.finger_length
    T = np.eye(4)
    T[:3, :3] = np.column_stack([jaw, np.cross(approach, jaw), approach])
    centre = cell.handling_point if centre is None else centre
    T[:3, 3] = centre - approach * (s / 2 + L - depth * s / 3 + cell.gripper.tip_gap + retreat)
    return T


def build_posture_table(cell: Cell) -> PostureTable:
    """Solve IK for every posture of both arms, keep the collision-free ones."""
    postures: list[Posture] = []
    keys = [(a, j, d) for a in range(6) for j in range(6) if not AXES[a] @ AXES[j] for d in (1, 2)]
    for arm_index, arm in enumerate(cell.arms):
        targets = [arm.to_base(tool_target(cell, AXES[a], AXES[j], d)) for a, j, d in keys]
        solutions = solve_ik(arm.robot, np.array(targets))
        families: dict[tuple[int, int], list[np.ndarray]] = {}
        for (a, j, d), sols in zip(keys, solutions):
            for q in sols:
                branch = _branch(families.setdefault((a, d), []), q)
                pre = _pregrasp(cell, arm, a, j, d, q)
                if pre is None or not _free(cell, arm, q, holding=True) or not _free(cell, arm, pre, False):
                    continue
                postures.append(Posture(arm_index, a, j, d, branch, q, pre))
    table = PostureTable(cell, postures)
    for i, p in enumerate(postures):
        table.by_key.setdefault((p.arm, p.approach, p.jaw, p.depth), []).append(i)
    table.pair_ok = _pairs(cell, postures)
    first, second = cell.arms
    table.roll_sign = (_roll_sign(first, 0), _roll_sign(second, 1))
    return table


def _branch(family: list[np.ndarray], q: np.ndarray) -> int:
    """Index of q's q1..q5 family (new index if none matches)."""
    for i, ref in enumerate(family):
        if np.abs(ref[:5] - q[:5]).max() < BRANCH_TOL:
            return i
    family.append(q)
    return len(family) - 1


def _pregrasp(cell: Cell, arm: CellArm, a: int, j: int, d: int, q: np.ndarray):
    """Joint vector retreated along the approach axis, on q's branch."""
    T = arm.to_base(tool_target(cell, AXES[a], AXES[j], d, retreat=cell.gripper.pregrasp_distance))
    sols = solve_ik(arm.robot, T[None], seeds=1, rng=_Seeded(q))[0]
    return sols[0] if sols and np.abs(sols[0] - q).max() < 1.0 else None


class _Seeded:
    """A stand-in generator whose `uniform` returns a given seed configuration."""

    def __init__(self, q):
        self.q = q

    def uniform(self, lo, hi, size):
        return np.broadcast_to(self.q, size).copy()


def _free(cell: Cell, arm: CellArm, q: np.ndarray, holding: bool) -> bool:
    caps = arm_capsules(cell, arm, q)
    return arm_clearance(cell, arm, caps, cell.handling_point, holding) >= cell.clearance


def _pairs(cell: Cell, postures: list[Posture]) -> np.ndarray:
    """ok[i, k]: postures i (arm 0) and k (arm 1) can both hold the cube."""
    caps = [arm_capsules(cell, cell.arms[p.arm], p.q) for p in postures]
    n = len(postures)
    ok = np.zeros((n, n), bool)
    for i, p in enumerate(postures):
        for k, r in enumerate(postures):
            if p.arm == 0 and r.arm == 1 and p.approach != r.approach and _jaws_fit(p, r, cell):
                ok[i, k] = ok[k, i] = holding_pair_clearance(caps[i], caps[k], cell.clearance)
    return ok


def _jaws_fit(p: Posture, r: Posture, cell: Cell) -> bool:
    """Grasp compatibility in world terms (the same test as grasps.compatible)."""
    I = np.eye(3, dtype=int)
    return compatible(p.grasp(I), r.grasp(I), cell.cube_size, cell.gripper.jaw_width)


def _roll_sign(arm: CellArm, index: int) -> float:
    """+1 if the last joint turns the tool about its own +z, −1 about −z; the
    planner needs the wrist roll to turn the gripper about its approach axis."""
    robot = arm.robot
    q = arm.home.copy()
    T0 = _KINEMATICS.of(robot).tool_pose(q)
    q[-1] += 1e-3
    T1 = _KINEMATICS.of(robot).tool_pose(q)
    w = T0[:3, :3].T @ T1[:3, :3]
    axis = np.array([w[2, 1] - w[1, 2], w[0, 2] - w[2, 0], w[1, 0] - w[0, 1]]) / 2e-3
    if abs(abs(axis[2]) - 1) > 1e-3 or np.linalg.norm(T1[:3, 3] - T0[:3, 3]) > 1e-6:
        raise CellError(
            f"arms[{index}].robot: the last joint must turn the gripper about its approach (tool z) "
            f"axis; the {arm.name} arm's turns about {np.round(axis, 3)} in the tool frame"
        )
    return float(np.sign(axis[2]))
