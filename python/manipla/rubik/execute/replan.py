"""Planning again when the cube is not as planned: the run's reaction at Localize.

The plan's Localize step stops a run before any arm moves when the cameras
find the cube elsewhere than the plan expects, or in another state (someone
put it down elsewhere, or turned a layer, since it was planned). The cell
is then as it was at the start, so the reaction is the seed's: look again,
plan for the cube as it is, and run that plan — at most `replans` times,
and only while the cameras read the cube with confidence and no arm has
moved. A failure later in a plan (a slip, a jam) is not planned around
here: the arms hold the cube and the run reports the step.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...cube import Cube
from ..cell import Cell
from ..planfile import plan_to_dict
from ..planner import RubikOptions, plan_rubik
from .run import RunResult, RunStatus, VisionSettings, resting_place
from .world import CellWorld

REPLANS = 2     # plans made again before the run gives up (a cube that keeps moving is not chased)


@dataclass(frozen=True)
class Attempt:
    """One plan run: its result, and the plan it ran."""

    plan: dict
    result: RunResult


def stopped_at_localize(result: RunResult) -> bool:
    """The run stopped at its Localize step because the cube was readable but not as planned
    (so nothing has moved), rather than unreadable or failed later."""
    first = result.steps[0] if result.steps else None
    return (result.status is RunStatus.FAILED and first is not None and first.skill == "Localize"
            and first.status == "failed" and "position_error_mm" in first.values)


def plan_for_seen(seen, cell: Cell, options: RubikOptions = RubikOptions(), cell_file: str | None = None,
                  progress: bool = False) -> dict:
    """The plan (as a plan file's dict) for the cube Localize read, where it was seen."""
    plan = plan_rubik(Cube.from_facelets(seen.facelets), cell, options, cube_position=resting_place(seen.pose, cell),
                      progress=progress)
    return plan_to_dict(plan, cell_file)


def run_replanning(plan: dict, cell: Cell, world: CellWorld, run, vision: VisionSettings,
                   options: RubikOptions = RubikOptions(), replans: int = REPLANS,
                   cell_file: str | None = None) -> list[Attempt]:
    """Run `plan` on `world` with `run(plan) -> RunResult`; while it stops at Localize with the cube
    not as planned, look, plan for what was seen, and run that. Every attempt, the last one last."""
    attempts = [Attempt(plan, run(plan))]
    while len(attempts) <= replans and stopped_at_localize(attempts[-1].result):
        _, seen = vision.look(world)
        if not seen.accepted:
            break
        data = plan_for_seen(seen, cell, options, cell_file)
        if data["status"] not in ("success", "solved_already"):
            break
        attempts.append(Attempt(data, run(data)))
    return attempts


__all__ = ["REPLANS", "Attempt", "plan_for_seen", "run_replanning", "stopped_at_localize"]
