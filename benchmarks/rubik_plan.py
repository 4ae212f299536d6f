"""Dual-arm Rubik planning: the execution-aware planner against the fixed policy.

    python benchmarks/rubik_plan.py [--cubes 50] [--seed 0]

For each seeded random cube, two full plans (solution search, grasp-state
DP, collision-free paths, symbolic replay) on the shipped cell:
(a) the first two-phase solution executed with the fixed policy (fixed arm
roles, clockwise half turns, each hold chosen for the next turn only), and
(b) manipla's execution-aware choice among many short solutions. Prints
planning time (total and per stage), skills, regrasps and estimated
execution time, with medians and the ratio (b)/(a). The cell's grasp graph
is loaded from (or built into) the user cache first and not timed.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

from manipla.cube import Cube, tables
from manipla.rubik.cell import load_cell
from manipla.rubik.costs import CostModel
from manipla.rubik.planner import RubikOptions, cell_graph, plan_rubik

STAGES = ("cell", "solve", "sequence", "motion", "check")


def run(cube: Cube, cell, policy: str) -> dict:
    t0 = time.perf_counter()
    plan = plan_rubik(cube, cell, RubikOptions(policy=policy))
    wall = time.perf_counter() - t0
    assert plan.status == "success", plan.reason
    return {"wall": wall, "stages": plan.stats["seconds"], "skills": len(plan.skills.steps),
            "regrasps": plan.chosen.regrasps, "estimate": plan.chosen.seconds, "moves": len(plan.chosen.moves),
            "realised": plan.skills.duration, "planned_paths": plan.stats["motions"]["planned"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cubes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    tables.load(progress=False)
    cell = load_cell()
    t0 = time.perf_counter()
    cell_graph(cell, CostModel())
    print(f"cell graph ready in {time.perf_counter() - t0:.1f} s (cache or build; not timed below)")
    rows = {"fixed": [], "execution-aware": []}
    for k in range(args.cubes):
        cube = Cube.random(args.seed + k)
        for policy in rows:
            rows[policy].append(run(cube, cell, policy))
        a, b = rows["fixed"][-1], rows["execution-aware"][-1]
        print(f"cube {args.seed + k:3d}: (a) {a['moves']} moves {a['regrasps']} regrasps {a['estimate']:.0f} s | "
              f"(b) {b['moves']} moves {b['regrasps']} regrasps {b['estimate']:.0f} s, planned in {b['wall']:.2f} s",
              flush=True)
    print(f"\n{args.cubes} random cubes, {platform.machine()}, {platform.processor() or 'cpu'}, "
          f"one process (the solver's first search uses all cores)\n")
    print("| | (a) first solution, fixed policy | (b) execution-aware | (b)/(a) |")
    print("|---|---|---|---|")
    med = {p: {k: statistics.median(r[k] for r in rs) for k in
               ("wall", "skills", "regrasps", "estimate", "moves", "realised")} for p, rs in rows.items()}
    p90 = {p: float(np.percentile([r["wall"] for r in rs], 90)) for p, rs in rows.items()}
    mean = {p: {k: statistics.mean(r[k] for r in rs) for k in ("regrasps", "estimate")} for p, rs in rows.items()}
    a, b = med["fixed"], med["execution-aware"]
    for label, key, fmt in (("planning time, median s", "wall", "{:.2f}"), ("face turns, median", "moves", "{:.0f}"),
                            ("skill steps, median", "skills", "{:.0f}"), ("regrasps, median", "regrasps", "{:.0f}"),
                            ("estimated execution s, median", "estimate", "{:.1f}"),
                            ("realised plan s, median", "realised", "{:.1f}")):
        print(f"| {label} | {fmt.format(a[key])} | {fmt.format(b[key])} | {b[key] / a[key]:.2f} |")
    print(f"| planning time, p90 s | {p90['fixed']:.2f} | {p90['execution-aware']:.2f} | |")
    for key, label in (("regrasps", "regrasps, mean"), ("estimate", "estimated execution s, mean")):
        print(f"| {label} | {mean['fixed'][key]:.1f} | {mean['execution-aware'][key]:.1f} | "
              f"{mean['execution-aware'][key] / mean['fixed'][key]:.2f} |")
    for policy in rows:
        stage = {s: statistics.median(r["stages"].get(s, 0.0) for r in rows[policy]) for s in STAGES}
        planned = sum(r["planned_paths"] for r in rows[policy])
        print(f"\n{policy}: median per stage " + ", ".join(f"{s} {v:.2f} s" for s, v in stage.items())
              + f"; {planned} transits planned by RRTConnect in all")


if __name__ == "__main__":
    main()
