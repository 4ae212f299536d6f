"""Forward kinematics of a Pinocchio model as a CasADi expression.

The PyPI Pinocchio wheel has no ``pinocchio.casadi``; walking the model's
joint placements and joint motions gives the same transforms as SX
expressions, so IPOPT gets exact first and second derivatives.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from .model import RobotModel


def _axis_rotation(axis: np.ndarray, angle) -> ca.SX:
    """Rodrigues' formula for a fixed unit axis and a symbolic angle."""
    x, y, z = (float(v) for v in axis / np.linalg.norm(axis))
    c, s = ca.cos(angle), ca.sin(angle)
    C = 1 - c
    return ca.vertcat(
        ca.horzcat(c + x * x * C, x * y * C - z * s, x * z * C + y * s),
        ca.horzcat(y * x * C + z * s, c + y * y * C, y * z * C - x * s),
        ca.horzcat(z * x * C - y * s, z * y * C + x * s, c + z * z * C),
    )


def _joint_motion(joint, q):
    """(R, p) of the joint's own motion for joint coordinate q."""
    kind = joint.shortname()
    if kind.startswith("JointModelR"):
        axis = {
            "JointModelRX": np.array([1.0, 0, 0]),
            "JointModelRY": np.array([0, 1.0, 0]),
            "JointModelRZ": np.array([0, 0, 1.0]),
        }.get(kind)
        if axis is None:
            axis = np.asarray(joint.extract().axis)
        return _axis_rotation(axis, q), ca.SX.zeros(3, 1)
    axis = {
        "JointModelPX": np.array([1.0, 0, 0]),
        "JointModelPY": np.array([0, 1.0, 0]),
        "JointModelPZ": np.array([0, 0, 1.0]),
    }.get(kind)
    if axis is None:
        axis = np.asarray(joint.extract().axis)
    return ca.SX.eye(3), ca.DM(axis) * q


def _compose(Ra, pa, Rb, pb):
    return ca.mtimes(Ra, Rb), pa + ca.mtimes(Ra, pb)


def joint_frames(robot: RobotModel, q: ca.SX) -> list[tuple[ca.SX, ca.SX]]:
    """(R, p) of every joint frame in the base frame, index = joint id."""
    model = robot.model
    frames = [(ca.SX.eye(3), ca.SX.zeros(3, 1))]
    for j in range(1, model.njoints):
        placement = model.jointPlacements[j]
        R0, p0 = frames[model.parents[j]]
        R1, p1 = _compose(R0, p0, ca.DM(placement.rotation), ca.DM(placement.translation))
        Rj, pj = _joint_motion(model.joints[j], q[model.joints[j].idx_q])
        frames.append(_compose(R1, p1, Rj, pj))
    return frames


def frame_pose(robot: RobotModel, frames, frame_name: str) -> tuple[ca.SX, ca.SX]:
    """(R, p) of a named Pinocchio frame, from the joint frames."""
    frame = robot.model.frames[robot.frame_id(frame_name)]
    R0, p0 = frames[frame.parentJoint]
    return _compose(R0, p0, ca.DM(frame.placement.rotation), ca.DM(frame.placement.translation))


def tool_pose_function(robot: RobotModel) -> ca.Function:
    """CasADi Function q ↦ (R_tool, p_tool) in the base frame."""
    q = ca.SX.sym("q", robot.nq)
    R, p = frame_pose(robot, joint_frames(robot, q), robot.tool_frame)
    return ca.Function(f"{robot.name}_tool", [q], [R, p], ["q"], ["R", "p"])


def points_function(robot: RobotModel, points: list[tuple[str, np.ndarray]]) -> ca.Function:
    """CasADi Function q ↦ 3×k matrix of body-fixed points in the base frame."""
    q = ca.SX.sym("q", robot.nq)
    frames = joint_frames(robot, q)
    cache: dict[str, tuple] = {}
    columns = []
    for body, local in points:
        if body not in cache:
            cache[body] = frame_pose(robot, frames, body)
        R, p = cache[body]
        columns.append(p + ca.mtimes(R, ca.DM(local)))
    return ca.Function(f"{robot.name}_points", [q], [ca.horzcat(*columns)])


__all__ = ["tool_pose_function", "points_function", "joint_frames", "frame_pose", "pin"]
