"""Collision geometry of the cell: arm capsules, gripper fingers, cube and table boxes.

Each arm is a set of capsules in the world: the links' capsules from the
robot model (the one ending at the tool frame, the palm, is shortened by its
radius so that its cap stops at the palm), and two finger capsules of the
parallel gripper. The cube and the table are axis-aligned boxes (the cube
is only ever held axis-aligned). Distances are computed here in numpy,
vectorised; the plan checker recomputes them with coal, independently.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..robots import Workspaces
from .cell import Cell, CellArm

_KINEMATICS = Workspaces()  # the planner's collision checks' own workspaces


@dataclass(frozen=True)
class Capsules:
    """k capsules: segment ends a, b (k×3, world) and radii (k); which are fingers."""

    a: np.ndarray
    b: np.ndarray
    radius: np.ndarray
    finger: np.ndarray  # bool: gripper finger or palm (allowed to touch a held cube)


@lru_cache(maxsize=None)
def _link_capsules(arm: CellArm):
    """(frame ids, local a, local b, radii, is_palm) of the arm's link capsules."""
    robot = arm.robot
    tool = robot.model.frames[robot.tool_id]
    ids, A, B, r, palm = [], [], [], [], []
    for c in robot.capsules:
        fid = robot.frame_id(c.body)
        a, b = np.array(c.a, float), np.array(c.b, float)
        ends_at_tool = robot.model.frames[fid].parentJoint == tool.parentJoint and np.allclose(
            robot.model.frames[fid].placement.act(b), tool.placement.translation
        )
        if ends_at_tool:
            b = b - c.radius * (b - a) / np.linalg.norm(b - a)
        ids.append(fid)
        A.append(a)
        B.append(b)
        r.append(c.radius)
        palm.append(ends_at_tool)
    return ids, np.array(A), np.array(B), np.array(r), np.array(palm)


def arm_capsules(cell: Cell, arm: CellArm, q: np.ndarray) -> Capsules:
    """The arm's capsules in the world at configuration q (fingers open)."""
    robot = arm.robot
    kin = _KINEMATICS.of(robot)
    kin.forward(q)
    ids, A, B, r, palm = _link_capsules(arm)
    out_a, out_b = [], []
    for fid, a, b in zip(ids, A, B):
        T = arm.base @ kin.frame(fid)
        out_a.append(T[:3, :3] @ a + T[:3, 3])
        out_b.append(T[:3, :3] @ b + T[:3, 3])
    tool = arm.base @ kin.frame(robot.tool_id)
    g = cell.gripper
    offset = cell.cube_size / 2 + g.finger_radius + g.finger_opening
    for side in (1, -1):
        base = tool[:3, 3] + side * offset * tool[:3, 0]
        out_a.append(base + g.finger_radius * tool[:3, 2])
        out_b.append(base + (g.finger_length - g.finger_radius) * tool[:3, 2])
    return Capsules(
        np.array(out_a),
        np.array(out_b),
        np.concatenate([r, [g.finger_radius] * 2]),
        np.concatenate([palm, [True, True]]),
    )


def arm_capsules_batch(cell: Cell, arm: CellArm, Q: np.ndarray):
    """Capsule ends of the arm at many configurations: (A, B) of shape n×k×3,
    radii (k) and the gripper mask (k), in the order of arm_capsules."""
    robot = arm.robot
    ids, A, B, r, palm = _link_capsules(arm)
    frames = list(ids) + [robot.tool_id]
    T = np.empty((len(Q), len(frames), 4, 4))
    kin = _KINEMATICS.of(robot)
    for i, q in enumerate(np.asarray(Q, float)):
        kin.forward(q)
        for j, fid in enumerate(frames):
            T[i, j] = kin.frame(fid)
    T = arm.base @ T
    R, p = T[:, :-1, :3, :3], T[:, :-1, :3, 3]
    links_a = np.einsum("nkij,kj->nki", R, A) + p
    links_b = np.einsum("nkij,kj->nki", R, B) + p
    tool = T[:, -1]
    g = cell.gripper
    offset = cell.cube_size / 2 + g.finger_radius + g.finger_opening
    fa, fb = [], []
    for side in (1, -1):
        base = tool[:, :3, 3] + side * offset * tool[:, :3, 0]
        fa.append(base + g.finger_radius * tool[:, :3, 2])
        fb.append(base + (g.finger_length - g.finger_radius) * tool[:, :3, 2])
    a = np.concatenate([links_a, np.stack(fa, axis=1)], axis=1)
    b = np.concatenate([links_b, np.stack(fb, axis=1)], axis=1)
    return a, b, np.concatenate([r, [g.finger_radius] * 2]), np.concatenate([palm, [True, True]])


def segment_distances(p0, p1, q0, q1) -> np.ndarray:
    """Distances between segments p0p1 and q0q1 (arrays of shape n×3)."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a = np.einsum("ij,ij->i", d1, d1)
    e = np.einsum("ij,ij->i", d2, d2)
    f = np.einsum("ij,ij->i", d2, r)
    c = np.einsum("ij,ij->i", d1, r)
    b = np.einsum("ij,ij->i", d1, d2)
    denom = a * e - b * b
    s = np.where(denom > 1e-12, np.clip((b * f - c * e) / np.where(denom > 1e-12, denom, 1), 0, 1), 0)
    t = (b * s + f) / np.maximum(e, 1e-12)
    s = np.where(
        t < 0,
        np.clip(-c / np.maximum(a, 1e-12), 0, 1),
        np.where(t > 1, np.clip((b - c) / np.maximum(a, 1e-12), 0, 1), s),
    )
    t = np.clip(t, 0, 1)
    return np.linalg.norm(p0 + d1 * s[:, None] - (q0 + d2 * t[:, None]), axis=1)


_SIDES = np.array(np.meshgrid(*[[-1, 0, 1]] * 3, indexing="ij")).reshape(3, -1).T  # 27 × 3


def segment_box_distances(p0, p1, centre, half) -> np.ndarray:
    """Exact distances from segments (n×3 ends) to one axis-aligned box.

    The squared distance along a segment is convex and piecewise quadratic;
    its minimum is an end point or the stationary point of one piece, and
    each piece is fixed by which side of each slab the point is on. So the
    stationary points of all 27 side patterns, clipped to the segment, plus
    the two ends, contain the minimiser.
    """
    d = p1 - p0
    bounds = centre + _SIDES * half  # 27 × 3
    active = _SIDES != 0
    num = -np.einsum("mk,nmk->nm", active, d[:, None, :] * (p0[:, None, :] - bounds[None]))
    den = np.einsum("mk,nk->nm", active, d * d)
    t = np.where(den > 1e-15, num / np.where(den > 1e-15, den, 1.0), 0.0)
    t = np.clip(np.concatenate([t, np.zeros((len(p0), 1)), np.ones((len(p0), 1))], axis=1), 0, 1)
    points = p0[:, None, :] + t[..., None] * d[:, None, :]
    gap = np.maximum(np.abs(points - centre) - half, 0)
    return np.sqrt((gap * gap).sum(axis=2).min(axis=1))


def capsule_box_clearance(c: Capsules, centre, half, mask=None) -> float:
    """Smallest distance between the (masked) capsules and a box (0 when touching or inside)."""
    keep = np.ones(len(c.radius), bool) if mask is None else mask
    if not keep.any():
        return np.inf
    return float(np.min(segment_box_distances(c.a[keep], c.b[keep], centre, half) - c.radius[keep]))


def capsule_pair_clearance(x: Capsules, y: Capsules, links_only: bool = False) -> float:
    """Smallest distance between any capsule of x and any capsule of y
    (links_only: leave out gripper-against-gripper pairs)."""
    grid_i, grid_j = np.meshgrid(np.arange(len(x.radius)), np.arange(len(y.radius)), indexing="ij")
    i, j = grid_i.ravel(), grid_j.ravel()
    if links_only:
        keep = ~(x.finger[i] & y.finger[j])
        i, j = i[keep], j[keep]
    d = segment_distances(x.a[i], x.b[i], y.a[j], y.b[j]) - x.radius[i] - y.radius[j]
    return float(d.min())


def holding_pair_clearance(x: Capsules, y: Capsules, clearance: float) -> bool:
    """Two grippers both holding the cube: their links keep the clearance;
    the grippers themselves (fingers and palms, at the cube) must only not
    interpenetrate."""
    return capsule_pair_clearance(x, y, links_only=True) >= clearance and capsule_pair_clearance(x, y) >= 0.0


def arm_clearance(cell: Cell, arm: CellArm, caps: Capsules, cube_centre, holding: bool) -> float:
    """Clearance of one arm from the table and the cube (a holding arm's
    gripper touches the cube by design; only its other links count)."""
    s = cell.cube_size / 2
    table = capsule_box_clearance(caps, cell.table_centre, cell.table_half)
    cube = capsule_box_clearance(caps, cube_centre, np.full(3, s), mask=~caps.finger if holding else None)
    return min(table, cube)
