"""plan_rubik: from a scrambled cube to a checked, timed skill plan.

Stages: the cell's posture table and grasp graph (built once per cell and
cost model, then reused); candidate solutions (the optimal ones when the
IDA* search proves the optimum in its budget, else two-phase, many views of
the cube); the execution-time DP for each candidate (sequencer.py) and, for the
report, the fixed policy on the first solution; expansion of the cheapest
into skills with collision-free paths; the symbolic replay as a check.
"""

from __future__ import annotations

import functools
import time
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from manipla.cube import Cube, Moves
from manipla.skills import SkillPlan, SkillStep, position, replay

from ..core import Status
from .cache import fingerprint, load_graph
from .carry import carry_verdict
from .cell import Cell, load_cell
from .choice import choose
from .costs import CostModel
from .domain import SKILLS, CubeWorld
from .expand import Expansion, localize_params
from .graph import GraspGraph, may_hold_alone
from .motion import MotionError, MotionPlanner
from .orientation import NORMALS, ROTATIONS
from .sequencer import Sequence, Sequencer
from .stand import stand_poses, start_costs

POLICIES = ("execution-aware", "fixed")
# Sequences tried, cheapest first, when a transit finds no collision-free path (RRTConnect's time
# is bounded, and an estimate's detour may have no path at all): the next candidate's regrasps differ.
MOTION_CANDIDATES = 3


@dataclass(frozen=True)
class RubikOptions:
    policy: str = "execution-aware"  # or "fixed": first solution, fixed roles (the baseline)
    length_budget: int = 1  # moves over the shortest solution found that may be chosen
    solver_time: float = 1.0  # seconds for the two-phase search for short solutions
    optimal_time: float = 1.0  # seconds for the optimal (IDA*) search first; 0: none
    variants: int = 16  # views of the cube solved for candidates
    realise: bool = True  # plan collision-free paths (else straight waypoints)
    costs: CostModel = field(default_factory=CostModel)

    def __post_init__(self):
        if self.policy not in POLICIES:
            raise ValueError(f"policy must be one of {', '.join(POLICIES)}, not {self.policy!r}")
        if not (isinstance(self.length_budget, int) and 0 <= self.length_budget <= 4):
            raise ValueError(f"length_budget must be an int in 0..4, got {self.length_budget!r}")
        if not self.solver_time > 0:
            raise ValueError(f"solver_time must be > 0, got {self.solver_time!r}")
        if not (isinstance(self.optimal_time, (int, float)) and self.optimal_time >= 0):
            raise ValueError(f"optimal_time must be ≥ 0 seconds, got {self.optimal_time!r}")
        if not (isinstance(self.variants, int) and 1 <= self.variants <= 48):
            raise ValueError(f"variants must be an int in 1..48, got {self.variants!r}")


@dataclass
class Estimate:
    moves: Moves
    seconds: float
    regrasps: int

    def to_dict(self) -> dict:
        return {
            "moves": " ".join(self.moves),
            "length": len(self.moves),
            "seconds": round(self.seconds, 3),
            "regrasps": self.regrasps,
        }


class RubikStatus(Status):
    """How a Rubik plan ended."""

    SUCCESS = "success"
    SOLVED_ALREADY = "solved_already"  # nothing to do but look at the cube
    INFEASIBLE = "infeasible"  # the cell cannot do it (the reason says what fails)
    MOTION_FAILED = "motion_failed"  # no collision-free path for some motion (best partial plan kept)

    @classmethod
    def successes(cls) -> frozenset[Status]:
        return frozenset({cls.SUCCESS, cls.SOLVED_ALREADY})


@dataclass
class RubikPlan:
    status: RubikStatus
    reason: str
    facelets: str
    cell: str
    chosen: Estimate | None
    shortest: Estimate | None
    fixed_policy: Estimate | None
    skills: SkillPlan
    stats: dict

    @property
    def ok(self) -> bool:
        return self.status.ok


# Grasp graphs in memory, keyed by what they are built from (cache.fingerprint: the cell's arms,
# robot models, cube, handling point, table, gripper and clearance, and the cost model), so that
# equal cells share one however many Cell objects there are (with_stand, a cell file read again);
# the most recently used few are kept.
_GRAPHS: OrderedDict[str, tuple[GraspGraph, Sequencer]] = OrderedDict()
GRAPHS_KEPT = 4


def cell_graph(cell: Cell, costs: CostModel, cache=None, progress: bool = False) -> tuple[GraspGraph, Sequencer]:
    """The grasp graph of a cell and cost model: from memory, the disk cache, or built."""
    key = fingerprint(cell, costs)
    if key in _GRAPHS:
        _GRAPHS.move_to_end(key)
    else:
        graph, _ = load_graph(cell, costs, cache, progress)
        _GRAPHS[key] = (graph, Sequencer(graph))
        while len(_GRAPHS) > GRAPHS_KEPT:
            _GRAPHS.popitem(last=False)
    return _GRAPHS[key]


def _out_of_reach(cell: Cell) -> str:
    """Why an arm cannot reach the handling point whatever its posture (its reach bound short of
    the point by more than a grasp's stand-off from the cube's centre), or ""."""
    stand_off = cell.cube_size * np.sqrt(3) / 2 + cell.gripper.finger_length
    for i, arm in enumerate(cell.arms):
        distance = float(np.linalg.norm((np.linalg.inv(arm.base) @ np.append(cell.handling_point, 1.0))[:3]))
        if distance > arm.robot.reach_bound + stand_off:
            return (
                f"arm {i} ({arm.name}) reaches at most {arm.robot.reach_bound:.2f} m from its base, and the "
                f"handling point is {distance:.2f} m away"
            )
    return ""


def plan_rubik(
    cube: Cube,
    cell: Cell | None = None,
    options: RubikOptions | None = None,
    cache=None,
    progress: bool = False,
    cube_position=None,
) -> RubikPlan:
    """Plan the dual-arm solution of `cube` in `cell` (default: the shipped cell), the cube
    standing at `cube_position` (m, world: where Localize found it; default the cell's stand).
    `cache`: folder of the cell's graph cache (default: the user cache)."""
    if not isinstance(cube, Cube):
        raise TypeError(f"cube must be a manipla.cube.Cube, not {type(cube).__name__}")
    options = options or RubikOptions()
    cell = cell or _default_cell()
    site = cell if cube_position is None else cell.with_stand(cube_position)
    stats: dict = {"seconds": {}}
    if cube.is_solved:
        look = SkillPlan(
            [
                SkillStep(
                    "Localize",
                    None,
                    localize_params(site),
                    position(),
                    0.0,
                    options.costs.localize_s,
                    note="the cube is already solved",
                )
            ]
        )
        none = Estimate((), options.costs.localize_s, 0)
        return RubikPlan(RubikStatus.SOLVED_ALREADY, "", cube.facelets, cell.name, none, none, none, look, stats)
    clock = time.perf_counter()

    def lap(name):
        nonlocal clock
        now = time.perf_counter()
        stats["seconds"][name] = round(now - clock, 4)
        clock = now

    carry = carry_verdict(cell, options.costs)
    stats["carry"] = carry.to_dict()
    if not carry.follows:
        return _failed(RubikStatus.INFEASIBLE, carry.reason, cube, cell, stats)
    far = _out_of_reach(cell)
    if far:
        return _failed(
            RubikStatus.INFEASIBLE,
            f"the two arms cannot hold the cube together at the handling point: {far}",
            cube,
            cell,
            stats,
        )
    graph, sequencer = cell_graph(cell, options.costs, cache, progress)
    picks = stand_poses(site, ROTATIONS[0])
    start, pick_of = start_costs(graph, picks)
    stats["graph"] = {
        "postures": len(graph.table.postures),
        "states": len(graph.nodes),
        "regrasp_edges": len(graph.edges),
    }
    lap("cell")
    if not graph.nodes:
        return _failed(
            RubikStatus.INFEASIBLE,
            "the two arms cannot hold the cube together at the handling point "
            "(no pair of grasps is reachable and collision-free)",
            cube,
            cell,
            stats,
        )
    if not picks:
        return _failed(RubikStatus.INFEASIBLE, "no arm can reach the cube on its stand from above", cube, cell, stats)
    if not np.isfinite(start).any():
        return _failed(
            RubikStatus.INFEASIBLE, "no arm can carry the cube from its stand into a two-handed hold", cube, cell, stats
        )
    choice = choose(cube, sequencer, start, options)
    stats["candidates"] = choice.candidates
    if options.policy != "fixed":
        stats["optimal"] = None if choice.optimum is None else choice.optimum.to_dict()
    ranked, shortest, fixed = choice.ranked, choice.shortest, choice.fixed
    stats["seconds"] |= choice.seconds  # solve, sequence
    clock = time.perf_counter()
    if not ranked:
        return _failed(RubikStatus.INFEASIBLE, "no candidate solution can be executed in this cell", cube, cell, stats)
    motions = MotionPlanner(site)
    for tried, chosen in enumerate(ranked[:MOTION_CANDIDATES], start=1):
        stats["motion_candidates"] = tried
        expansion = Expansion(graph, motions, site, realise=options.realise)
        try:
            skills, placed = expansion.run(chosen, pick_of[chosen.start], _put_back(graph, chosen, site))
            break
        except MotionError as exc:
            failure = exc
    else:
        which = "the only candidate" if tried == 1 else f"each of the {tried} cheapest candidates"
        return _failed(RubikStatus.MOTION_FAILED, f"{failure} (in {which})", cube, cell, stats, partial=expansion.plan)
    stats["motions"] = dict(motions.stats)
    lap("motion")
    final = _replay(cube, cell, skills)
    lap("replay")
    stats["seconds"]["total"] = round(sum(stats["seconds"].values()), 4)
    status = RubikStatus.SUCCESS if final.cube.is_solved else RubikStatus.INFEASIBLE
    reason = "" if final.cube.is_solved else "the replayed plan does not solve the cube"
    if status == "success" and not placed:
        reason = "the cube is solved but stays in the hands: no arm can put it back on its stand"
    return RubikPlan(
        status,
        reason,
        cube.facelets,
        cell.name,
        _estimate(graph, chosen),
        _estimate(graph, shortest),
        _estimate(graph, fixed),
        skills,
        stats,
    )


@functools.cache
def _default_cell() -> Cell:
    """The shipped cell, read once."""
    return load_cell()


def _put_back(graph: GraspGraph, sequence: Sequence, cell: Cell) -> list:
    """(placer, stand pose, final orientation) options for ending on the stand."""
    node = sequence.steps[-1].node_after if sequence.steps else sequence.start
    r, a, b = graph.nodes[node]
    R = ROTATIONS[r]
    out = []
    for placer in (0, 1):
        posture = graph.table.postures[(a, b)[placer]]
        if not may_hold_alone(posture, cell.gripper.solo_hold_layers):
            continue  # it carries the cube alone to the stand
        g = posture.grasp(R)
        for r_end, R_end in enumerate(ROTATIONS):
            if not np.array_equal(R_end @ NORMALS[g.face], [0, 0, 1]):
                continue
            for pose in stand_poses(cell, R_end, depths=(g.depth,)):
                if pose.arm == placer and pose.grasp() == g:
                    out.append((placer, pose, r_end))
    return out


def _replay(cube: Cube, cell: Cell, skills: SkillPlan) -> CubeWorld:
    world = CubeWorld(
        cube.facelets,
        cube_size=cell.cube_size,
        jaw_width=cell.gripper.jaw_width,
        solo_hold_layers=cell.gripper.solo_hold_layers,
    )
    return replay(skills.steps, SKILLS, world)


def _estimate(graph: GraspGraph, s: Sequence | None) -> Estimate | None:
    return None if s is None else Estimate(s.moves, s.cost, s.regrasps(graph))


def _failed(status: RubikStatus, reason: str, cube, cell, stats, partial: SkillPlan | None = None) -> RubikPlan:
    return RubikPlan(status, reason, cube.facelets, cell.name, None, None, None, partial or SkillPlan(), stats)
