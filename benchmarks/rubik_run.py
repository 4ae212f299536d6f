"""Rubik plans executed in the simulated cell: how many cubes end solved, and at what cost.

    python benchmarks/rubik_run.py [--cubes 20] [--first-seed 1] [--scramble "U R"] [--plans DIR] [--plan FILE]

For each seeded random cube (or the scrambles given): put it in the shipped
cell's simulation, read it and find it with the cameras (Localize, as
`manipla rubik run` does), plan for what they saw, execute the plan in
MuJoCo through the agents (manipla.rubik.execute), and read the final cube
from the simulated cubies. A cube the cameras misread would show here as
unsolved; one they cannot read counts as not solved. Prints a row per cube —
solved or what went wrong, executed against planned time, the steps that
did not end done, wall and CPU time per simulated second (the CPU time of
the process, the measure that holds on a shared machine), the peak wrist torque
about the turning axis in its turns, the largest tactile slip and the
re-grasps (a grasp felt at the wrong depth, done again) — and the totals. The
issue's targets: at least 19 of 20 solved, executed time within 10 % of
planned, at least real time on one core (CPU per simulated second ≤ 1).
Plans are searched for a fixed time, so the same seed can give another plan
on a busier machine: `--plans DIR` keeps them, to re-run one as it was.
`--plan FILE` (a plan from `manipla rubik plan -o` or `--plans`) executes
that plan as it is, without looking or planning: an in-process run is
repeatable, so the same file gives the same run, which is how speed is
compared.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from manipla.cube import Cube
from manipla.cube import tables
from manipla.rubik.cell import load_cell
from manipla.rubik.execute.replan import plan_for_seen, run_replanning
from manipla.rubik.execute.run import VisionSettings, execute, planned_offset
from manipla.rubik.execute.world import CellWorld


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cubes", type=int, default=20)
    parser.add_argument("--first-seed", type=int, default=1)
    parser.add_argument("--scramble", action="append", help="a scramble instead of random cubes (repeatable)")
    parser.add_argument("--plans", metavar="DIR", help="save each plan here (re-run one with manipla rubik run --plan)")
    parser.add_argument(
        "--plan",
        action="append",
        metavar="FILE",
        help="execute this plan file as it is, without looking or planning (repeatable): the same "
        "run every time, to compare speed",
    )
    args = parser.parse_args()
    plans = [_read_plan(parser, f) for f in args.plan or []]
    sys.stdout.reconfigure(line_buffering=True)
    tables.load(progress=False)
    cell = load_cell()
    cubes = (
        [(s, Cube.from_moves(s)) for s in args.scramble]
        if args.scramble
        else [(f"seed {k}", Cube.random(k)) for k in range(args.first_seed, args.first_seed + args.cubes)]
    )
    vision = VisionSettings()
    rows, unplanned = [], 0
    print(
        f"{'cube':<12} {'moves':>5} {'result':<10} {'executed/planned':>17} {'wall/sim':>8} {'cpu/sim':>7} {'turn τ':>7} "
        f"{'slip':>6} {'regr':>4}  not done"
    )
    for name, cube in [] if plans else cubes:
        world = CellWorld.build(cell, cube.facelets)
        _, seen = vision.look(world)
        if not seen.accepted:  # counted as not solved: nothing was planned
            print(f"{name:<12} {'-':>5} {'not read':<10} {seen.status.value}: {seen.reason}")
            unplanned += 1
            continue
        data = plan_for_seen(seen, cell)
        if data["status"] != "success":  # counted as not solved: the run never started
            print(f"{name:<12} {'-':>5} {'no plan':<10} {data['reason']}")
            unplanned += 1
            continue
        if args.plans:
            Path(args.plans).mkdir(parents=True, exist_ok=True)
            (Path(args.plans) / f"{name.replace(' ', '_')}.json").write_text(json.dumps(data))
        rows.append(_run(name, data, cell, world, vision))
    for name, data in plans:
        rows.append(
            _run(
                name,
                data,
                cell,
                CellWorld.build(cell, data["facelets"], cube_offset=planned_offset(data, cell)),
                vision,
            )
        )
    _totals(rows, unplanned)


def _read_plan(parser, path: str) -> tuple[str, dict]:
    try:
        return Path(path).stem, json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        parser.error(f"--plan: {path}: {exc}")


def _run(name: str, data: dict, cell, world, vision) -> tuple:
    """Execute one plan on `world` (planning again if Localize finds the cube moved); print its row."""
    cpu = time.process_time()
    result = run_replanning(data, cell, world, lambda d: execute(d, cell, world=world, vision=vision), vision)[
        -1
    ].result
    cpu = time.process_time() - cpu
    moves = data["estimates"]["chosen"]["length"] if data["estimates"]["chosen"] else 0
    bad = [f"{s.index} {s.skill} {s.status}" for s in result.steps if s.status != "done"]
    ratio, cpu_ratio = result.wall_time / max(result.sim_time, 1e-9), cpu / max(result.sim_time, 1e-9)
    torque = max((s.values.get("peak_axis_torque_Nm", 0.0) for s in result.steps if s.skill == "Turn"), default=0.0)
    slip = max((s.values.get("peak_slip_mm", 0.0) for s in result.steps), default=0.0)
    print(
        f"{name:<12} {moves:>5} {result.status.value:<10} {result.sim_time:7.1f}/{result.planned_duration:5.1f} s "
        f"{ratio:8.2f} {cpu_ratio:7.2f} {torque:5.2f}Nm {slip:4.1f}mm {result.regrasps:4d}  "
        f"{'; '.join(bad[:1]) or '-'}" + (f" ({result.reason})" if result.status.value == "failed" else "")
    )
    return (
        result.solved,
        result.sim_time / max(result.planned_duration, 1e-9),
        ratio,
        torque,
        result.regrasps,
        cpu_ratio,
    )


def _totals(rows: list[tuple], unplanned: int) -> None:
    print(f"solved {sum(r[0] for r in rows)} of {len(rows) + unplanned} cubes ({unplanned} not read or without a plan)")
    if rows:
        solved = [r for r in rows if r[0]]
        times = (
            f"executed/planned time of the solved median {np.median([r[1] for r in solved]):.3f} "
            f"(max {max(r[1] for r in solved):.3f})"
            if solved
            else "no cube solved"
        )
        print(
            f"of the {len(rows)} run: {times}; re-grasps per cube median "
            f"{np.median([r[4] for r in rows]):.0f}; wall per simulated second median "
            f"{np.median([r[2] for r in rows]):.2f}, CPU per simulated second median "
            f"{np.median([r[5] for r in rows]):.2f}; peak torque about a turning axis {max(r[3] for r in rows):.2f} N·m"
        )


if __name__ == "__main__":
    main()
