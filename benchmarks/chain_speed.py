"""CPU per closed-chain plan, warm: the planner's speed alone, scene by scene.

For each scene and mode (compiled, interpreted), in a process of its own: one
plan builds the solver (compiling its C, or loading the cached library), then
RUNS plans of the same problem; printed are the first plan's set-up (CPU, the
C compiler's included: `stats.setup_time`) and the median and minimum CPU of
the warm plans (`time.process_time`), with IPOPT's iterations and where the
initial path came from. Scenes: the examples (`beam_over_box`, `beam`,
`beam_6dof`) and generated ones (`gen:SEED`, `manipla.chain.generated`).

    python benchmarks/chain_speed.py beam_over_box gen:9 ... [--runs 9] [--modes compiled interpreted]

A fresh `$MANIPLA_CACHE` makes the first compiled plan compile.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # CPU time: no idle BLAS/MUMPS threads

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "chain"


def load(scene: str):
    from manipla.chain import load_scene, scene_from_dict
    from manipla.chain.generated import generated_scene

    if scene.startswith("gen:"):
        return scene_from_dict(generated_scene(int(scene[4:])))
    return load_scene(EXAMPLES / f"{scene}.yaml")


def measure(scene: str, mode: str, runs: int) -> dict:
    """In this process: the first plan, then `runs` warm plans."""
    from manipla.chain import plan_closed_chain

    problem, options, _ = load(scene)
    options = replace(options, compiled=mode == "compiled")
    first = plan_closed_chain(problem, options)
    times = []
    for _ in range(runs):
        started = time.process_time()
        result = plan_closed_chain(problem, options)
        times.append(time.process_time() - started)
    return {
        "scene": scene,
        "mode": mode,
        "status": str(result.status),
        "setup": first.stats.setup_time,
        "solver": first.stats.solver.split(" ")[0],
        "median": statistics.median(times),
        "min": min(times),
        "iterations": result.stats.iterations,
        "initial_path": result.stats.initial_path,
        "objective": result.stats.objective,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenes", nargs="+")
    parser.add_argument("--runs", type=int, default=9)
    parser.add_argument("--modes", nargs="+", default=["compiled", "interpreted"], choices=["compiled", "interpreted"])
    parser.add_argument("--one", nargs=2, metavar=("SCENE", "MODE"), help=argparse.SUPPRESS)  # a child's job
    args = parser.parse_args()
    if args.one:
        print(json.dumps(measure(*args.one, args.runs)))
        return
    print("| scene | mode | status | first set-up (s) | warm CPU median / min (s) | iterations | initial path |")
    print("|---|---|---|---|---|---|---|")
    for scene in args.scenes:
        for mode in args.modes:
            run = subprocess.run(
                [sys.executable, __file__, "--runs", str(args.runs), "--one", scene, mode, scene],
                capture_output=True,
                text=True,
                check=True,
            )
            r = json.loads(run.stdout.strip().splitlines()[-1])
            print(
                f"| {r['scene']} | {r['mode']} | {r['status']} | {r['setup']:.2f} ({r['solver']}) | "
                f"{r['median']:.3f} / {r['min']:.3f} | {r['iterations']} | {r['initial_path']} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
