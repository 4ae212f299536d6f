"""Collision-free joint paths for one arm while the rest of the cell stands still.

A motion is first tried as the straight joint-space line, checked densely;
if that collides, OMPL's RRTConnect plans around the obstacle in the arm's
joint box and the path is shortcut (OMPL's PathSimplifier), then checked
densely again by the same test. The world seen by the moving arm: the table,
the other arm at its configuration, and the cube — either standing still at
its place, or carried by the moving arm (then it moves with the gripper:
its corners must not go below the table top, and its circumscribed sphere
must keep clear of the other arm).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import ManiplaError
from ..robots import Workspaces
from .cell import Cell
from .collision import arm_capsules, arm_capsules_batch, segment_box_distances, segment_distances

_KINEMATICS = Workspaces()  # the motion planner's own kinematics workspaces

RESOLUTION = 0.02  # rad: largest joint step between checked samples
PLAN_TIME = 1.0  # s of RRTConnect per motion
SIMPLIFY_TIME = 0.1  # s of shortcutting per planned path


class MotionError(ManiplaError, RuntimeError):
    """No collision-free path was found for a motion; the message says which."""


class _Graze(Exception):
    """A planned path grazed an obstacle between OMPL's samples: plan it again, finer."""


@dataclass(frozen=True)
class Scene:
    """What a moving arm must avoid."""

    mover: int
    other_q: np.ndarray | None  # the other arm's joints (None: at home)
    cube_centre: np.ndarray | None  # a standing cube (None: carried or absent)
    carried_from: np.ndarray | None  # joints at which the mover grasped the carried cube
    holding: bool  # the mover's gripper is closed on the cube


class MotionPlanner:
    def __init__(self, cell: Cell):
        self.cell = cell
        self.stats = {"straight": 0, "via_home": 0, "planned": 0, "failed": 0, "checks": 0}
        self._static: dict = {}

    def valid(self, scene: Scene, Q: np.ndarray) -> np.ndarray:
        """Whether each configuration (rows of Q) of the mover is collision-free."""
        cell = self.cell
        Q = np.atleast_2d(Q)
        n = len(Q)
        self.stats["checks"] += n
        arm = cell.arms[scene.mover]
        A, B, r, grip = arm_capsules_batch(cell, arm, Q)
        k = len(r)
        oc = self._other_capsules(scene)
        table = (
            segment_box_distances(A.reshape(-1, 3), B.reshape(-1, 3), cell.table_centre, cell.table_half).reshape(n, k)
            - r
        )
        ok = table.min(axis=1) >= cell.clearance
        ok &= _pair_clearance(A, B, r, grip, oc, links_only=scene.holding) >= cell.clearance
        centres = None
        if scene.carried_from is not None:
            centres, corners = _carried_cube(cell, scene.mover, Q, scene.carried_from)
            ok &= _carried_free(cell, centres, corners, oc)
        elif scene.cube_centre is not None:
            centres = np.broadcast_to(scene.cube_centre, (n, 3))
        if centres is not None:
            keep = ~grip if scene.holding else np.ones(k, bool)
            rel_a = (A[:, keep] - centres[:, None]).reshape(-1, 3)
            rel_b = (B[:, keep] - centres[:, None]).reshape(-1, 3)
            cube = segment_box_distances(rel_a, rel_b, np.zeros(3), np.full(3, cell.cube_size / 2))
            ok &= (cube.reshape(n, -1) - r[keep]).min(axis=1) >= cell.clearance
        return ok

    def _other_capsules(self, scene: Scene):
        key = (scene.mover, None if scene.other_q is None else scene.other_q.tobytes())
        if key not in self._static:
            other = self.cell.arms[1 - scene.mover]
            self._static[key] = arm_capsules(self.cell, other, other.home if scene.other_q is None else scene.other_q)
        return self._static[key]

    def segment_valid(self, scene: Scene, q0: np.ndarray, q1: np.ndarray) -> bool:
        n = max(2, int(np.ceil(np.abs(q1 - q0).max() / RESOLUTION)) + 1)
        return bool(self.valid(scene, q0 + np.linspace(0, 1, n)[:, None] * (q1 - q0)).all())

    def connect(self, scene: Scene, waypoints: list[np.ndarray]) -> np.ndarray:
        """A valid joint path through the given waypoints: each leg straight
        if possible, else through the arm's home, else planned; raises MotionError."""
        home = self.cell.arms[scene.mover].home
        path = [np.asarray(waypoints[0], float)]
        for q0, q1 in zip(waypoints[:-1], waypoints[1:]):
            if np.allclose(q0, q1):
                continue
            if self.segment_valid(scene, q0, q1):
                self.stats["straight"] += 1
                path.append(np.asarray(q1, float))
            elif self.segment_valid(scene, q0, home) and self.segment_valid(scene, home, q1):
                self.stats["via_home"] += 1
                path.extend([home.copy(), np.asarray(q1, float)])
            else:
                path.extend(self._planned(scene, q0, q1)[1:])
        return np.array(path)

    def _planned(self, scene: Scene, q0: np.ndarray, q1: np.ndarray) -> list[np.ndarray]:
        for attempt in (0, 1):
            try:
                return self._plan(scene, q0, q1, attempt=attempt)
            except _Graze:
                pass
        return self._plan(scene, q0, q1, attempt=2)  # grazing again raises MotionError

    def _plan(self, scene: Scene, q0: np.ndarray, q1: np.ndarray, depth: int = 0, attempt: int = 0) -> list[np.ndarray]:
        """RRTConnect from q0 to q1. A planned edge that fails our dense test
        (it grazes the clearance between OMPL's samples) is planned again, up
        to two levels deep; if that still fails, the whole leg is planned
        again with OMPL checking twice as densely, up to two more times."""
        import ompl.base as ob
        import ompl.geometric as og
        import ompl.util as ou

        ou.setLogLevel(ou.LOG_ERROR)
        lim = self.cell.arms[scene.mover].robot.limits
        n = len(q0)
        space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        for i in range(n):
            bounds.setLow(i, float(lim.lower[i]))
            bounds.setHigh(i, float(lim.upper[i]))
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        ss.setStateValidityChecker(lambda s: bool(self.valid(scene, np.array([[s[i] for i in range(n)]]))[0]))
        si = ss.getSpaceInformation()
        # OMPL's resolution is a fraction of the space's extent, its steps are
        # measured in L2: this makes its checks at least as dense as ours (L∞).
        si.setStateValidityCheckingResolution(RESOLUTION / 2**attempt / space.getMaximumExtent())
        validator = _BatchMotionValidator(si, lambda Q: self.valid(scene, Q), n, RESOLUTION / 2**attempt)
        si.setMotionValidator(validator)
        start, goal = space.allocState(), space.allocState()
        for i in range(n):
            start[i], goal[i] = float(q0[i]), float(q1[i])
        ss.setStartAndGoalStates(start, goal)
        ss.setPlanner(og.RRTConnect(si))
        solved = ss.solve(PLAN_TIME)
        if solved != ob.PlannerStatus.PlannerStatusType.EXACT_SOLUTION:
            self.stats["failed"] += 1
            raise MotionError(f"arm {scene.mover}: no collision-free path found in {PLAN_TIME} s ({solved.asString()})")
        ss.simplifySolution(SIMPLIFY_TIME)
        states = ss.getSolutionPath().getStates()
        vertices = [np.array([s[i] for i in range(n)]) for s in states]
        path = [vertices[0]]
        for a, b in zip(vertices[:-1], vertices[1:]):
            if self.segment_valid(scene, a, b):
                path.append(b)
            elif depth < 2:
                path.extend(self._plan(scene, a, b, depth + 1, attempt)[1:])
            elif attempt < 2:
                raise _Graze()
            else:
                self.stats["failed"] += 1
                raise MotionError(f"arm {scene.mover}: the planned path fails the dense check")
        self.stats["planned"] += 1
        return path


def _batch_motion_validator_class():
    """OMPL's MotionValidator, checking a whole edge in one vectorised call.

    OMPL's own discrete validator calls the state checker once per sample,
    and each Python call costs about a millisecond of overhead; checking
    the samples of an edge together makes planning several times faster
    at the same density (steps of at most ``step`` in L2, so also in L∞)."""
    import ompl.base as ob

    class BatchMotionValidator(ob.MotionValidator):
        def __init__(self, si, valid, n: int, step: float):
            super().__init__(si)
            self._valid, self._n, self._step = valid, n, step

        def checkMotion(self, s1, s2, *last_valid):
            if last_valid:
                raise NotImplementedError("the planners used here never ask for the last valid state")
            a = np.array([s1[i] for i in range(self._n)])
            b = np.array([s2[i] for i in range(self._n)])
            samples = max(1, int(np.ceil(np.linalg.norm(b - a) / self._step)))
            t = np.arange(1, samples + 1)[:, None] / samples
            return bool(self._valid(a + t * (b - a)).all())

    return BatchMotionValidator


def _BatchMotionValidator(si, valid, n: int, step: float):
    return _batch_motion_validator_class()(si, valid, n, step)


def _pair_clearance(A, B, r, grip, other, links_only: bool) -> np.ndarray:
    """Per configuration, the smallest distance to the other arm's capsules."""
    n, k, _ = A.shape
    m = len(other.radius)
    grid_i, grid_j = np.meshgrid(np.arange(k), np.arange(m), indexing="ij")
    i, j = grid_i.ravel(), grid_j.ravel()
    if links_only:
        keep = ~(grip[i] & other.finger[j])
        i, j = i[keep], j[keep]
    d = segment_distances(
        A[:, i].reshape(-1, 3), B[:, i].reshape(-1, 3), np.tile(other.a[j], (n, 1)), np.tile(other.b[j], (n, 1))
    )
    return (d.reshape(n, -1) - r[i] - other.radius[j]).min(axis=1)


def _carried_cube(cell: Cell, mover: int, Q: np.ndarray, q_grasp: np.ndarray):
    """Centres (n×3) and corners (n×8×3) of a cube grasped at q_grasp (taken
    from the handling point or the stand, whichever is nearer) when the arm
    is at each row of Q."""
    from manipla.robots.transforms import inverse

    arm = cell.arms[mover]
    T_grasp = arm.base @ _KINEMATICS.of(arm.robot).tool_pose(q_grasp)
    centre = min((cell.handling_point, cell.stand), key=lambda p: np.linalg.norm(T_grasp[:3, 3] - p))
    half = cell.cube_size / 2
    points = np.vstack(
        [centre, centre + half * np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])]
    )
    local = (inverse(T_grasp) @ np.c_[points, np.ones(9)].T)[:3].T
    out = np.empty((len(Q), 9, 3))
    for i, q in enumerate(Q):
        T = arm.base @ _KINEMATICS.of(arm.robot).tool_pose(q)
        out[i] = local @ T[:3, :3].T + T[:3, 3]
    return out[:, 0], out[:, 1:]


def _carried_free(cell: Cell, centres: np.ndarray, corners: np.ndarray, other_caps) -> np.ndarray:
    """The carried cube may rest on the table (its corners not below the
    top) and keeps the clearance from the other arm (circumscribed sphere)."""
    n = len(centres)
    flat = corners.reshape(-1, 3)
    inside = np.all(np.abs(flat - cell.table_centre) < cell.table_half - 1e-6, axis=1).reshape(n, 8)
    radius = cell.cube_size * np.sqrt(3) / 2
    m = len(other_caps.radius)
    d = segment_distances(
        np.repeat(centres, m, 0), np.repeat(centres, m, 0), np.tile(other_caps.a, (n, 1)), np.tile(other_caps.b, (n, 1))
    )
    sphere = (d.reshape(n, m) - other_caps.radius).min(axis=1) - radius
    return ~inside.any(axis=1) & (sphere >= cell.clearance)
