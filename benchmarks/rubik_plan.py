"""Dual-arm Rubik planning: the execution-aware planner against the fixed policy.

    python benchmarks/rubik_plan.py [--cubes 50] [--seed 0] [--short 20]

For each seeded random cube, two full plans (solution search, grasp-state
DP, collision-free paths, symbolic replay) on the shipped cell:
(a) the first two-phase solution executed with the fixed policy (fixed arm
roles, clockwise half turns, each hold chosen for the next turn only), and
(b) manipla's execution-aware choice among many short solutions. Prints
planning time (total and per stage), skills, regrasps and estimated
execution time, with medians and the ratio (b)/(a). The cell's grasp graph
is loaded from (or built into) the user cache first and not timed.

With --short N: first, N seeded short scrambles (5–15 random face turns),
the choice of solution only (candidates and DP, no paths): its face turns
against the optimum (IDA* without a budget), and its estimated execution
time against the two-phase candidates alone (optimal_time 0).
"""

from __future__ import annotations

import argparse
import platform
import random
import statistics
import time

import numpy as np

from manipla.cube import Cube, solve, tables
from manipla.rubik.cell import load_cell
from manipla.rubik.choice import choose
from manipla.rubik.costs import CostModel
from manipla.rubik.orientation import ROTATIONS
from manipla.rubik.planner import RubikOptions, cell_graph, plan_rubik
from manipla.rubik.stand import stand_poses, start_costs

FACE_TURNS = [f + s for f in "URFDLB" for s in ("", "'", "2")]

STAGES = ("cell", "solve", "sequence", "motion", "replay")


def run(cube: Cube, cell, policy: str) -> dict:
    t0 = time.perf_counter()
    plan = plan_rubik(cube, cell, RubikOptions(policy=policy))
    wall = time.perf_counter() - t0
    assert plan.status == "success", plan.reason
    return {
        "wall": wall,
        "stages": plan.stats["seconds"],
        "skills": len(plan.skills.steps),
        "regrasps": plan.chosen.regrasps,
        "estimate": plan.chosen.seconds,
        "moves": len(plan.chosen.moves),
        "realised": plan.skills.duration,
        "planned_paths": plan.stats["motions"]["planned"],
    }


def short_scrambles(cell, count: int, seed: int) -> None:
    """Chosen face turns vs the optimum, and estimated time vs the two-phase candidates alone."""
    graph, sequencer = cell_graph(cell, CostModel())
    start = start_costs(graph, stand_poses(cell, ROTATIONS[0]))[0]
    rng, rows = random.Random(seed), []
    for k in range(count):
        cube = Cube.from_moves([rng.choice(FACE_TURNS) for _ in range(rng.randint(5, 15))])
        optimum = solve(cube, optimal=True, timeout=None, progress=False).length
        t0 = time.perf_counter()
        new = choose(cube, sequencer, start, RubikOptions())
        wall = time.perf_counter() - t0
        old = choose(cube, sequencer, start, RubikOptions(optimal_time=0))
        a, b = old.ranked[0], new.ranked[0]
        rows.append((optimum, len(a.moves), len(b.moves), a.cost, b.cost, wall))
        print(
            f"short {k:2d}: optimum {optimum:2d} | two-phase only {len(a.moves):2d} moves ~{a.cost:.0f} s | "
            f"with the optimal search {len(b.moves):2d} moves ~{b.cost:.0f} s ({new.optimum.status}), "
            f"chosen in {wall:.2f} s",
            flush=True,
        )
    extra = {label: [r[i] - r[0] for r in rows] for label, i in (("two-phase only", 1), ("with optimal", 2))}
    for label, e in extra.items():
        print(f"{label}: {sum(x > 0 for x in e)}/{count} above the optimum, {sum(e)} extra face turns in all")
    print(
        f"estimated execution, sum: {sum(r[3] for r in rows):.0f} s two-phase only, "
        f"{sum(r[4] for r in rows):.0f} s with the optimal search; choice time median "
        f"{statistics.median(r[5] for r in rows):.2f} s\n"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cubes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--short", type=int, default=0, metavar="N", help="N short scrambles first (choice only)")
    args = ap.parse_args()
    tables.load(progress=False)
    cell = load_cell()
    t0 = time.perf_counter()
    cell_graph(cell, CostModel())
    print(f"cell graph ready in {time.perf_counter() - t0:.1f} s (cache or build; not timed below)")
    if args.short:
        short_scrambles(cell, args.short, args.seed)
    if args.cubes:
        random_cubes(cell, args.cubes, args.seed)


def random_cubes(cell, cubes: int, seed: int) -> None:
    """(a) the fixed policy on the first solution against (b) the execution-aware plan."""
    rows = {"fixed": [], "execution-aware": []}
    for k in range(cubes):
        cube = Cube.random(seed + k)
        for policy in rows:
            rows[policy].append(run(cube, cell, policy))
        a, b = rows["fixed"][-1], rows["execution-aware"][-1]
        print(
            f"cube {seed + k:3d}: (a) {a['moves']} moves {a['regrasps']} regrasps {a['estimate']:.0f} s | "
            f"(b) {b['moves']} moves {b['regrasps']} regrasps {b['estimate']:.0f} s, planned in {b['wall']:.2f} s",
            flush=True,
        )
    print(
        f"\n{cubes} random cubes, {platform.machine()}, {platform.processor() or 'cpu'}, "
        f"one process (the solver's first search uses all cores)\n"
    )
    print("| | (a) first solution, fixed policy | (b) execution-aware | (b)/(a) |")
    print("|---|---|---|---|")
    med = {
        p: {
            k: statistics.median(r[k] for r in rs)
            for k in ("wall", "skills", "regrasps", "estimate", "moves", "realised")
        }
        for p, rs in rows.items()
    }
    p90 = {p: float(np.percentile([r["wall"] for r in rs], 90)) for p, rs in rows.items()}
    mean = {p: {k: statistics.mean(r[k] for r in rs) for k in ("regrasps", "estimate")} for p, rs in rows.items()}
    a, b = med["fixed"], med["execution-aware"]
    for label, key, fmt in (
        ("planning time, median s", "wall", "{:.2f}"),
        ("face turns, median", "moves", "{:.0f}"),
        ("skill steps, median", "skills", "{:.0f}"),
        ("regrasps, median", "regrasps", "{:.0f}"),
        ("estimated execution s, median", "estimate", "{:.1f}"),
        ("realised plan s, median", "realised", "{:.1f}"),
    ):
        print(f"| {label} | {fmt.format(a[key])} | {fmt.format(b[key])} | {b[key] / a[key]:.2f} |")
    print(f"| planning time, p90 s | {p90['fixed']:.2f} | {p90['execution-aware']:.2f} | |")
    for key, label in (("regrasps", "regrasps, mean"), ("estimate", "estimated execution s, mean")):
        print(
            f"| {label} | {mean['fixed'][key]:.1f} | {mean['execution-aware'][key]:.1f} | "
            f"{mean['execution-aware'][key] / mean['fixed'][key]:.2f} |"
        )
    for policy in rows:
        stage = {s: statistics.median(r["stages"].get(s, 0.0) for r in rows[policy]) for s in STAGES}
        planned = sum(r["planned_paths"] for r in rows[policy])
        print(
            f"\n{policy}: median per stage "
            + ", ".join(f"{s} {v:.2f} s" for s, v in stage.items())
            + f"; {planned} transits planned by RRTConnect in all"
        )


if __name__ == "__main__":
    main()
