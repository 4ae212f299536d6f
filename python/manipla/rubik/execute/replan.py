"""Planning again when the cube is not as planned: the run's reactions at Localize and after a failure.

The plan's Localize step stops a run before any arm moves when the cameras
find the cube elsewhere than the plan expects, or in another state (someone
put it down elsewhere, or turned a layer, since it was planned). The cell
is then as it was at the start, so the reaction is the seed's: look again,
plan for the cube as it is, and run that plan.

A step that fails after the arms have taken the cube (a layer that jams
beyond its retry, a grasp that slips) stops the run with the cube held and
its state in doubt. The reaction re-establishes it by sensing: the arms put
the cube back on its stand and go home (rubik.putdown, planned from the
joints as they stand), the cameras read it, and the rest is planned from
what they read. Either way at most `replans` new plans are made, and only
while the cameras read the cube with confidence.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...cube import Cube
from ..cell import Cell
from ..planfile import plan_to_dict
from ..planner import RubikOptions, plan_rubik
from ..putdown import plan_put_down, put_down_to_dict
from .run import RunResult, RunStatus, VisionSettings, resting_place
from .world import CellWorld

REPLANS = 2  # plans made again before the run gives up (a cube that keeps moving is not chased)


@dataclass(frozen=True)
class Attempt:
    """One plan run: its result, the plan it ran, and why it was run."""

    plan: dict
    result: RunResult
    why: str = "the plan"


def stopped_at_localize(result: RunResult) -> bool:
    """The run stopped at its Localize step because the cube was readable but not as planned
    (so nothing has moved), rather than unreadable or failed later."""
    first = result.steps[0] if result.steps else None
    return (
        result.status is RunStatus.FAILED
        and first is not None
        and first.skill == "Localize"
        and first.status == "failed"
        and "position_error_mm" in first.values
    )


def plan_for_seen(
    seen, cell: Cell, options: RubikOptions = RubikOptions(), cell_file: str | None = None, progress: bool = False
) -> dict:
    """The plan (as a plan file's dict) for the cube Localize read, where it was seen."""
    plan = plan_rubik(
        Cube.from_facelets(seen.facelets),
        cell,
        options,
        cube_position=resting_place(seen.pose, cell),
        progress=progress,
    )
    return plan_to_dict(plan, cell_file)


def stopped_holding(result: RunResult) -> int | None:
    """When the run failed after its Localize (an arm may hold the cube), the number of its
    steps it finished in order before the first that did not; else None."""
    if result.status is not RunStatus.FAILED or stopped_at_localize(result):
        return None
    finished = next((i for i, s in enumerate(result.steps) if s.status != "done"), len(result.steps))
    return finished if finished > 0 else None


def measured_joints(world: CellWorld) -> list[np.ndarray]:
    """Each arm's joints as the simulation has them (what its EDP reports)."""
    scene = world.scene
    return [scene.data.qpos[scene.arm(arm.name).qpos].copy() for arm in world.cell.arms]


def run_replanning(
    plan: dict,
    cell: Cell,
    world: CellWorld,
    run,
    vision: VisionSettings,
    options: RubikOptions = RubikOptions(),
    replans: int = REPLANS,
    cell_file: str | None = None,
) -> list[Attempt]:
    """Run `plan` on `world` with `run(plan) -> RunResult`. While it stops at Localize with the cube
    not as planned, look, plan for what was seen, and run that; when it fails with the cube
    taken, put the cube down first (a run of its own). Every attempt, the last one last."""
    attempts = [Attempt(plan, run(plan))]
    made = 0
    while made < replans:
        last = attempts[-1]
        finished = stopped_holding(last.result)
        if finished is not None:
            put_down = plan_put_down(last.plan, finished, measured_joints(world), cell, options.costs)
            if not put_down.ok:
                break
            data = put_down_to_dict(put_down, last.plan)
            attempts.append(Attempt(data, run(data), f"put the cube back on its stand after: {last.result.reason}"))
            if attempts[-1].result.status not in (RunStatus.SOLVED, RunStatus.UNSOLVED):
                break
        elif not stopped_at_localize(last.result):
            break
        _, seen = vision.look(world)
        if not seen.accepted:
            break
        data = plan_for_seen(seen, cell, options, cell_file)
        if data["status"] not in ("success", "solved_already"):
            break
        made += 1
        attempts.append(Attempt(data, run(data), f"planned again for the cube the cameras read: {seen.facelets}"))
    return attempts


__all__ = [
    "REPLANS",
    "Attempt",
    "measured_joints",
    "plan_for_seen",
    "run_replanning",
    "stopped_at_localize",
    "stopped_holding",
]
