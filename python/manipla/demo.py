"""The main demonstration: two arms solve a random cube; then carry a beam over a box.

The Rubik planner (manipla.rubik) turns a random cube into a checked skill
plan for the shipped two-arm cell — solutions, grasps, regrasps, paths — and
prints the summary and the start of the timeline; the plan, its timeline
picture and snapshots of the cell go to demo-out/. Then a one-move
scramble is put in the simulated cell (MuJoCo: a physical cube, fingers
that hold by friction), read and found by the cameras (Localize), planned
for as seen, and executed through the agents, and the cube's final state
is read from the simulation. The closed chain is the
reference scenario beam_over_box (two 5-DOF arms carry a 1 m beam over a
box), planned, checked independently, and drawn.
"""

from __future__ import annotations

import json
import sys
import time

from pathlib import Path

from manipla.cube import Cube
from manipla.cube import tables as cube_tables
from manipla.cube.net import text_net

OUT = Path("demo-out")


def main(seed: int | None = None, as_json: bool = False, execute: bool = True, chain_scene: str | None = None) -> int:
    """`chain_scene`: the closed chain's scene file (default: examples/chain/beam_over_box.yaml, skipped
    when manipla is installed without the examples)."""
    if chain_scene is not None:  # a file the user names must be there before minutes of planning
        from manipla.examples import example

        example("chain/beam_over_box.yaml", chain_scene, "--chain-scene")
    seed = time.time_ns() % 2**32 if seed is None else seed
    cube_tables.load(progress=not as_json)
    cube = Cube.random(seed)
    rubik = rubik_demo(cube, progress=not as_json and sys.stderr.isatty())
    run = run_demo("U") if execute else {"status": "skipped", "solved": None}
    chain = closed_chain_demo(scene=chain_scene)
    ok = rubik["status"] == "success" and run["solved"] is not False and chain.get("status") in ("success", "skipped")
    if as_json:
        print(
            json.dumps(
                {"seed": seed, "facelets": cube.facelets, "rubik": rubik, "run": run, "closed_chain": chain}, indent=2
            )
        )
        return 0 if ok else 1
    print(f"random cube (seed {seed}):  {cube.facelets}\n")
    print(text_net(cube))
    print(f"\ndual-arm solve (manipla.rubik, shipped cell): {rubik['text']}")
    if execute:
        print(
            f"\nexecuted in the simulated cell (scramble {run['scramble']!r}; manipla rubik run): the cameras "
            f"read {run['seen_facelets']}; {run['status']} — {run['reason']}"
            + (
                f"; {run['executed_duration_s']:.1f} s simulated for {run['planned_duration_s']:.1f} s planned, "
                f"{run['wall_time_s']:.0f} s of wall time"
                if "wall_time_s" in run
                else ""
            )
        )
    if chain_scene is None:
        print("\nclosed chain: two 5-DOF arms carry a 1 m beam over a box (examples/chain/beam_over_box.yaml)")
    else:
        print(f"\nclosed chain: {chain_scene}")
    if chain["status"] == "skipped":
        print(f"  skipped: {chain['reason']}")
    elif chain["status"] != "success":
        print(f"  {chain['status']}: {chain.get('reason', '')}")
    else:
        print(
            f"  {chain['status']}: IPOPT {chain['iterations']} iterations, {chain['cpu_time']:.2f} s CPU; "
            f"executed path closed to {chain['dense_residual']:.1e}, clearance ≥ "
            f"{chain['dense_clearance'] * 1000:.1f} mm (checked by Pinocchio + coal); "
            f"time-scaled to {chain['duration']:.2f} s"
        )
        print(f"  picture: {chain['picture']}")
    return 0 if ok else 1


def rubik_demo(cube: Cube, progress: bool = False) -> dict:
    """Plan the cube's dual-arm solution; write the plan and its pictures."""
    from manipla.rubik.cell import load_cell
    from manipla.rubik.command import _summary, _summary_text
    from manipla.rubik.draw import draw_moments
    from manipla.rubik.planfile import plan_to_dict, write_plan
    from manipla.rubik.planner import plan_rubik
    from manipla.rubik.show import timeline_svg, timeline_text

    cell = load_cell()
    plan = plan_rubik(cube, cell, progress=progress)
    data = plan_to_dict(plan)
    OUT.mkdir(exist_ok=True)
    files = {"plan": OUT / "rubik-plan.json", "timeline": OUT / "rubik-timeline.svg", "cell": OUT / "rubik-cell.png"}
    write_plan(plan, files["plan"])
    arms = [a.name for a in cell.arms]
    if plan.status == "success":
        files["timeline"].write_text(timeline_svg(data, arms))
        draw_moments(data, cell, str(files["cell"]))
    summary = _summary(data)
    text = _summary_text(summary, str(files["plan"])) + "\n\n" + timeline_text(data, arms, 12)
    if plan.status == "success":
        text += f"\n  pictures: {files['timeline']}, {files['cell']}"
    return {"status": plan.status, "summary": summary, "files": {k: str(v) for k, v in files.items()}, "text": text}


def run_demo(scramble: str) -> dict:
    """Put the scrambled cube in the simulated cell, read it with the cameras, plan for what they saw
    and execute the plan through the agents (as `manipla rubik run --scramble` does)."""
    from manipla.rubik.cell import load_cell
    from manipla.rubik.execute.replan import plan_for_seen, run_replanning
    from manipla.rubik.execute.run import VisionSettings, execute
    from manipla.rubik.execute.world import CellWorld

    cell, vision = load_cell(), VisionSettings()
    world = CellWorld.build(cell, Cube.from_moves(scramble).facelets)
    _, seen = vision.look(world)
    if not seen.accepted:
        return {
            "scramble": scramble,
            "status": "not_localized",
            "reason": seen.reason,
            "solved": False,
            "seen_facelets": seen.facelets,
        }
    plan = plan_for_seen(seen, cell)
    if plan["status"] not in ("success", "solved_already"):
        return {
            "scramble": scramble,
            "status": plan["status"],
            "reason": plan["reason"],
            "solved": False,
            "seen_facelets": seen.facelets,
        }
    attempts = run_replanning(plan, cell, world, lambda data: execute(data, cell, world=world, vision=vision), vision)
    result = attempts[-1].result.to_dict()
    return {
        "scramble": scramble,
        "seen_facelets": seen.facelets,
        **{
            k: result[k]
            for k in (
                "status",
                "reason",
                "solved",
                "final_facelets",
                "executed_duration_s",
                "planned_duration_s",
                "wall_time_s",
            )
        },
    }


def closed_chain_demo(out_dir: Path = OUT, scene: str | Path | None = None) -> dict:
    """Plan, check, time-scale and draw the reference closed-chain scenario (or the scene file given);
    skipped when the reference scene is not found (manipla installed without the repository's examples)."""
    from manipla.examples import ExampleNotFound, example

    try:
        scene = example("chain/beam_over_box.yaml", scene, "--chain-scene")
    except ExampleNotFound as exc:
        if scene is not None:
            raise
        return {"status": "skipped", "reason": str(exc)}
    import numpy as np

    from manipla.chain import load_scene, plan_closed_chain
    from manipla.chain.checker import PathChecker
    from manipla.chain.plot import plot_plan
    from manipla.chain.timing import time_scale

    problem, options, _ = load_scene(scene)
    result = plan_closed_chain(problem, options)
    path = result.path
    if not result.success or path is None:
        return {"status": result.status, "reason": result.reason}
    Q = path(np.linspace(0.0, 1.0, 1000))
    report = PathChecker(problem.mechanism).check(Q, problem.q_start, problem.q_goal)
    out_dir.mkdir(exist_ok=True)
    picture = plot_plan(problem, result, out_dir / "beam_over_box.png")
    return {
        "status": result.status if report.ok() else "check_failed",
        "iterations": result.stats.iterations,
        "cpu_time": result.stats.cpu_time,
        "dense_residual": report.max_closure_residual,
        "dense_clearance": report.min_clearance,
        "duration": time_scale(path).duration,
        "picture": str(picture),
    }
