"""An independent check of a closed-chain path: Pinocchio and coal only.

Nothing here uses the planner's CasADi expressions: the object pose is
recomputed through each arm with Pinocchio's forward kinematics, and every
sphere's clearance with coal's GJK/EPA signed distance, so a planner bug
cannot hide behind the same bug in its own check.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np

from ..robots.transforms import inverse, pose, pose_error
from .mechanism import Box, Floor, Mechanism


@dataclass
class CheckReport:
    max_closure_residual: float
    min_clearance: float
    max_limit_violation: float
    start_error: float
    goal_error: float

    def ok(self, closure_tol: float = 1e-9, clearance: float = 0.0, end_tol: float = 1e-9) -> bool:
        return (
            self.max_closure_residual <= closure_tol
            and self.min_clearance >= clearance
            and self.max_limit_violation <= 1e-9
            and self.start_error <= end_tol
            and self.goal_error <= end_tol
        )


class PathChecker:
    """Closure, clearance and limits of configurations of one mechanism."""

    def __init__(self, mechanism: Mechanism):
        self.m = mechanism
        self._obstacles = [_coal_obstacle(o) for o in mechanism.obstacles]
        self._request = coal.DistanceRequest()
        self._kinematics = [arm.robot.kinematics() for arm in mechanism.arms]  # the checker's own workspaces

    def object_poses(self, q: np.ndarray) -> list[np.ndarray]:
        """The object pose seen through each arm (passive joints applied)."""
        m, out = self.m, []
        passive_at = sum(a.robot.nq for a in m.arms)
        for arm, sl, kin in zip(m.arms, m.arm_slices, self._kinematics):
            T = arm.base @ kin.tool_pose(q[sl]) @ inverse(arm.grasp)
            if arm.passive is not None:
                theta = q[passive_at + m.passive.index(arm.passive)]
                c = arm.passive.point
                T = T @ pose(c) @ pose(rotation=_rodrigues(arm.passive.axis, -theta)) @ pose(-c)
            out.append(T)
        return out

    def closure_residual(self, q: np.ndarray) -> float:
        poses = self.object_poses(q)
        return max(float(np.linalg.norm(pose_error(poses[0], T))) for T in poses[1:])

    def sphere_centres(self, q: np.ndarray) -> list[tuple[np.ndarray, float]]:
        m, out = self.m, []
        for arm, sl, kin in zip(m.arms, m.arm_slices, self._kinematics):
            kin.forward(q[sl])
            for body, local, radius in arm.spheres:
                T = arm.base @ kin.frame(arm.robot.frame_id(body))
                out.append((T[:3, :3] @ local + T[:3, 3], radius))
        T_obj = self.object_poses(q)[0]
        out += [(T_obj[:3, :3] @ c + T_obj[:3, 3], r) for c, r in m.object_spheres]
        return out

    def clearance(self, q: np.ndarray) -> float:
        best = np.inf
        for centre, radius in self.sphere_centres(q):
            tf = coal.Transform3s()
            tf.setTranslation(centre)
            for geometry, placement in self._obstacles:
                result = coal.DistanceResult()
                best = min(best, coal.distance(coal.Sphere(radius), tf, geometry, placement, self._request, result))
        return float(best)

    def check(self, Q: np.ndarray, q_start: np.ndarray, q_goal: np.ndarray) -> CheckReport:
        Q = np.asarray(Q, dtype=float)
        over = np.maximum(Q - self.m.upper, self.m.lower - Q).max()
        return CheckReport(
            max_closure_residual=max(self.closure_residual(q) for q in Q),
            min_clearance=min(self.clearance(q) for q in Q) if self._obstacles else np.inf,
            max_limit_violation=float(max(over, 0.0)),
            start_error=float(np.abs(Q[0] - q_start).max()),
            goal_error=float(np.abs(Q[-1] - q_goal).max()),
        )


def _rodrigues(axis: np.ndarray, angle: float) -> np.ndarray:
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _coal_obstacle(obstacle: Box | Floor):
    placement = coal.Transform3s()
    if isinstance(obstacle, Floor):
        return coal.Halfspace(np.array([0.0, 0.0, 1.0]), obstacle.height), placement
    placement.setTranslation(np.asarray(obstacle.centre, dtype=float))
    placement.setRotation(np.asarray(obstacle.rotation, dtype=float))
    return coal.Box(*(2 * np.asarray(obstacle.half_extents, dtype=float))), placement
