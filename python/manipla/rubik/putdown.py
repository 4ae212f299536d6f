"""Putting the cube back on its stand from where a run stopped, so that it can be looked at again.

A run that stops after the arms have taken the cube (a layer that jams
beyond its retry, a grasp that slips) leaves the cube in the hands, in a
state the controller can no longer vouch for: a layer may have turned part
way. The seed's executive re-establishes the state by sensing and plans
the rest from it; here that is: put the cube down on its stand, send the
arms home, and let Localize read it (execute.replan). This module plans
the first half from the joints as measured: which arm holds what follows
from replaying the plan's finished steps on the symbolic cube (domain.py);
the placing arm is one that may carry the cube alone, setting it down with
its gripped face up (a grasp from above, as at the start); every motion is
planned afresh from where the arms stand (motion.py), so none passes
through the cube, the table or the other arm — except that the other arm's
jaws first slide straight off the cube along the tool's axis, the way they
came (an arm stopped part way through a turn stands closer to the cube
than the planner's clearance), and the carried cube is modelled where the
placer's grasp holds it by design (its posture's), since the arm stands a
degree or two from that posture after a compliant hold.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Sequence

import numpy as np

from manipla.skills import PlanViolation, SkillPlan, replay

from .cell import Cell
from .costs import CostModel
from .domain import SKILLS, CubeWorld
from .expand import Expansion
from .graph import GraspGraph, may_hold_alone
from .motion import MotionError, MotionPlanner
from .orientation import NORMALS, ROTATIONS
from .planfile import FORMAT, VERSION, plan_cell, skills_from_dict
from .planner import cell_graph
from .stand import stand_poses


class PutDownStatus(str, Enum):
    PLANNED = "planned"  # the steps put the cube on its stand and the arms home
    NOT_IN_HANDS = "not_in_hands"  # the plan's finished steps do not replay (a plan that is not this cell's)
    NO_PLACER = "no_placer"  # no holding arm may carry the cube alone onto the stand
    NO_PATH = "no_path"  # every way to put it down needs a motion with no free path


@dataclass(frozen=True)
class PutDown:
    """The put-down's status and reason, what the finished steps leave the cube as (the state
    Localize should read unless a layer moved), and the steps."""

    status: PutDownStatus
    reason: str
    believed_facelets: str
    skills: SkillPlan

    @property
    def ok(self) -> bool:
        return self.status is PutDownStatus.PLANNED


def plan_put_down(
    plan: dict, finished: int, joints: Sequence[np.ndarray], cell: Cell, costs: CostModel = CostModel()
) -> PutDown:
    """Steps that put the cube of `plan` back on its stand and both arms home, when the run
    finished the plan's first `finished` steps and the arms stand at `joints` (rad, per arm)."""
    site = plan_cell(plan, cell)
    try:
        state = _state_after(plan, finished, cell)
    except PlanViolation as exc:
        return PutDown(
            PutDownStatus.NOT_IN_HANDS,
            f"the plan's first {finished} steps do not replay: {exc}",
            plan["facelets"],
            SkillPlan(),
        )
    graph, _ = cell_graph(cell, costs)
    expansion = _expansion_at(graph, site, joints)
    holding = (state.holds[0] is not None, state.holds[1] is not None)
    if state.place == "stand":
        try:
            expansion.let_go_on_stand(holding)
        except MotionError as exc:
            return PutDown(
                PutDownStatus.NO_PATH,
                f"the arms cannot leave the cube on its stand: {exc}",
                state.facelets,
                SkillPlan(),
            )
        return PutDown(
            PutDownStatus.PLANNED,
            "the cube is on its stand: the arms let go and go home",
            state.facelets,
            expansion.plan,
        )
    return _from_hands(graph, site, joints, state)


def put_down_to_dict(put_down: PutDown, plan: dict) -> dict:
    """The put-down as a plan file's dict the executive runs (no Localize: the cube is in hand)."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "status": put_down.status.value,
        "reason": put_down.reason,
        "cell": plan.get("cell"),
        "cell_file": plan.get("cell_file"),
        "facelets": put_down.believed_facelets,
        "estimates": {"chosen": None, "shortest": None, "fixed_policy": None},
        "duration": round(put_down.skills.duration, 6),
        "steps": [s.to_dict() for s in put_down.skills.steps],
        "stats": {},
    }


def _state_after(plan: dict, finished: int, cell: Cell) -> CubeWorld:
    start = CubeWorld(
        plan["facelets"],
        cube_size=cell.cube_size,
        jaw_width=cell.gripper.jaw_width,
        solo_hold_layers=cell.gripper.solo_hold_layers,
    )
    return replay(skills_from_dict(plan).steps[:finished], SKILLS, start)


def _expansion_at(graph: GraspGraph, site: Cell, joints: Sequence[np.ndarray]) -> Expansion:
    expansion = Expansion(graph, MotionPlanner(site), site)
    expansion.q = [np.asarray(q, float).copy() for q in joints]
    return expansion


def _from_hands(graph: GraspGraph, site: Cell, joints, state: CubeWorld) -> PutDown:
    R = ROTATIONS[state.orientation]
    tried, failures = 0, []
    for placer in (0, 1):
        grasp = state.holds[placer]
        posture = _nearest_posture(graph, placer, R, grasp, joints[placer]) if grasp else None
        if posture is None or not may_hold_alone(posture, site.gripper.solo_hold_layers):
            continue
        other = 1 - placer
        retreat = _retreat(graph, other, R, state.holds[other], joints[other])
        for r_end, pose in _stand_options(site, placer, grasp):
            tried += 1
            expansion = _expansion_at(graph, site, joints)
            try:
                expansion.put_on_stand(placer, pose, r_end, retreat, slide_off=True, grasped_at=posture.q)
            except MotionError as exc:
                failures.append(str(exc))
                continue
            return PutDown(
                PutDownStatus.PLANNED,
                f"arm {placer} puts the cube on its stand ({grasp.name}, orientation {r_end})",
                state.facelets,
                expansion.plan,
            )
    if not tried:
        return PutDown(
            PutDownStatus.NO_PLACER,
            "no arm that holds the cube may carry it alone onto its stand "
            f"(holds: {[g.name if g else None for g in state.holds]})",
            state.facelets,
            SkillPlan(),
        )
    return PutDown(
        PutDownStatus.NO_PATH,
        f"none of the {tried} ways to put the cube down has free paths ({failures[-1]})",
        state.facelets,
        SkillPlan(),
    )


def _nearest_posture(graph: GraspGraph, arm: int, R: np.ndarray, grasp, q: np.ndarray):
    """The posture table's posture of `arm` making `grasp` on a cube of orientation R nearest to
    the measured joints `q` (its IK branch), or None."""
    ids = graph.table.lookup(arm, R, grasp)
    if not ids:
        return None
    return min((graph.table.postures[i] for i in ids), key=lambda p: float(np.abs(p.q - q).max()))


def _retreat(graph: GraspGraph, arm: int, R: np.ndarray, grasp, q: np.ndarray) -> np.ndarray | None:
    """Where an arm that holds backs off to after letting go: its posture's pre-grasp, moved as
    far as the arm stands from that posture (a wrist rolled part way through a turn keeps its
    roll, and the back-off stays along the tool's axis); None when it does not hold."""
    if grasp is None:
        return None
    posture = _nearest_posture(graph, arm, R, grasp, q)
    return None if posture is None else posture.pregrasp + (np.asarray(q, float) - posture.q)


def _stand_options(site: Cell, placer: int, grasp) -> list:
    """(orientation, stand pose) pairs with the gripped face up and `placer` making `grasp`."""
    out = []
    for r_end, R_end in enumerate(ROTATIONS):
        if not np.array_equal(R_end @ NORMALS[grasp.face], [0, 0, 1]):
            continue
        out += [
            (r_end, pose)
            for pose in stand_poses(site, R_end, depths=(grasp.depth,))
            if pose.arm == placer and pose.grasp() == grasp
        ]
    return out


__all__ = ["PutDown", "PutDownStatus", "plan_put_down", "put_down_to_dict"]
