"""Taking the cube from its stand and putting it back.

On the stand the cube rests with its U face up (as the camera localised it,
orientation I); an arm can only take it from above, two layers deep, with
its jaws along one of the four horizontal axes. Each such pick is solved by
IK once; picking costs the reach from home, the grasp, and carrying the cube
to the handling point in the posture the first hold needs. The start cost
of every grasp state is the cheapest pick that leads to it, plus the other
arm's reach and grasp.
"""

from __future__ import annotations

import functools

from dataclasses import dataclass

import numpy as np

from .cell import Cell
from .collision import arm_capsules, arm_clearance
from .graph import GraspGraph
from .ik import solve_ik
from .orientation import ROTATIONS
from .postures import AXES, Posture, tool_target

DOWN = 5  # AXES[5] = (0, 0, -1): approaching from above
HORIZONTAL = (0, 1, 2, 3)


@dataclass(frozen=True)
class StandPose:
    """An arm's grasp of the cube on the stand from above."""

    arm: int
    jaw: int
    depth: int
    q: np.ndarray
    pregrasp: np.ndarray
    R: np.ndarray  # the cube's orientation on the stand (U up: I)

    def grasp(self):
        return Posture(self.arm, DOWN, self.jaw, self.depth, 0, self.q, self.pregrasp).grasp(self.R)


def stand_poses(cell: Cell, R: np.ndarray, depths=(2,)) -> list[StandPose]:
    """All collision-free grasps from above of a cube standing in orientation R."""
    return [StandPose(arm, jaw, depth, q, pre, R) for depth in depths for arm, jaw, q, pre in _from_above(cell, depth)]


@functools.lru_cache(maxsize=32)
def _from_above(cell: Cell, depth: int) -> tuple[tuple[int, int, np.ndarray, np.ndarray], ...]:
    """(arm, jaw, q, pregrasp) of every collision-free grasp from above `depth` layers deep. They do
    not depend on how the cube is turned, only on where it stands, so the pick and each put-back
    orientation share one set of IK solves (a Cell is compared by identity: with_stand makes another)."""
    out = []
    for arm_index, arm in enumerate(cell.arms):
        for jaw in HORIZONTAL:
            T = [
                arm.to_base(tool_target(cell, AXES[DOWN], AXES[jaw], depth, retreat, cell.stand))
                for retreat in (0.0, cell.gripper.pregrasp_distance)
            ]
            q_sols, pre_sols = solve_ik(arm.robot, np.array(T))
            for q in q_sols:
                pre = min(pre_sols, key=lambda p: np.abs(p - q).max(), default=None)
                if pre is None or np.abs(pre - q).max() > 1.0:
                    continue
                caps = arm_capsules(cell, arm, q)
                if arm_clearance(cell, arm, caps, cell.stand, holding=True) >= cell.clearance:
                    out.append((arm_index, jaw, _frozen(q), _frozen(pre)))
                    break
    return tuple(out)


def start_costs(graph: GraspGraph, picks: list[StandPose]) -> tuple[np.ndarray, dict]:
    """Seconds from both arms at home and the cube on the stand to each
    grasp state, and the pick that achieves it."""
    t = graph.table
    cell, c = t.cell, graph.costs
    cost = np.full(len(graph.nodes), np.inf)
    choice: dict[int, StandPose] = {}
    for pick in picks:
        arm = cell.arms[pick.arm]
        lim = arm.robot.limits
        g = pick.grasp()
        take = c.localize_s + c.grasp_s + _time(c, lim, [arm.home, pick.pregrasp, pick.q, pick.pregrasp])
        for node, (r, a, b) in enumerate(graph.nodes):
            mine, other = (a, b) if pick.arm == 0 else (b, a)
            if mine not in t.lookup(pick.arm, ROTATIONS[r], g):
                continue
            p, o = t.postures[mine], t.postures[other]
            olim = cell.arms[o.arm].robot.limits
            total = (
                take
                + _time(c, lim, [pick.pregrasp, p.q])
                + _time(c, olim, [cell.arms[o.arm].home, o.pregrasp, o.q])
                + c.grasp_s
            )
            if total < cost[node]:
                cost[node], choice[node] = total, pick
    return cost, choice


def _time(costs, lim, points) -> float:
    return costs.path_time(np.array(points), lim.velocity, lim.acceleration)


def _frozen(q: np.ndarray) -> np.ndarray:
    """A read-only copy: the cached joints are shared by every StandPose made from them."""
    q = np.array(q, float)
    q.setflags(write=False)
    return q
