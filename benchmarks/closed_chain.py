"""Closed-chain planning side by side: manipla's Ritz planner vs OMPL.

For each scenario, RUNS start/goal pairs (the scene's own, then object poses
perturbed by up to ±2 cm and ±3° of yaw, solved by IK) are planned by
manipla and by OMPL's constrained planners (ProjectedStateSpace with
RRTConnect and BKPIECE1, AtlasStateSpace with RRTConnect; simplified), all
on the same closure constraint and sphere model. Every path is scored as
executed, by the reference metrics (manipla.chain.metrics), with an
independent checker (Pinocchio + coal). CPU time is per query; manipla's
one-time solver set-up is reported separately.

    python benchmarks/closed_chain.py [--runs 20] [--scenarios beam_over_box ...]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")  # CPU time: no idle BLAS/MUMPS threads on either side
sys.path.insert(0, str(Path(__file__).parent))
from ompl_closed_chain import METHODS, plan_ompl  # noqa: E402

from manipla.chain import load_scene, plan_closed_chain  # noqa: E402
from manipla.chain.checker import PathChecker  # noqa: E402
from manipla.chain.initial import min_clearance, reach_poses  # noqa: E402
from manipla.chain.metrics import path_metrics, resample  # noqa: E402
from manipla.robots.transforms import rot_z  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "chain"
SCENARIOS = ["beam_over_box", "beam", "beam_6dof"]


def perturbed(problem, rng):
    """A start/goal pair near the scene's: object poses moved, IK re-solved."""
    m = problem.mechanism
    ends = []
    for q in (problem.q_start, problem.q_goal):
        for _ in range(50):
            T = m.object_pose(q)
            T[:3, 3] += rng.uniform(-0.02, 0.02, 3)
            T[:3, :3] = rot_z(np.radians(rng.uniform(-3, 3))) @ T[:3, :3]
            Q, err = reach_poses(m, [T], q[None, :], np.ones(6), iterations=100)
            if err[0] < 1e-9 and min_clearance(m, Q)[0] > 0.005 and np.all(Q[0] >= m.lower) \
                    and np.all(Q[0] <= m.upper):
                ends.append(Q[0])
                break
        else:
            raise RuntimeError("no valid perturbed end found")
    return replace(problem, q_start=ends[0], q_goal=ends[1])


def score(problem, Q, checker):
    return path_metrics(checker, Q, problem.desired_pose, problem.weights)


def run_scenario(name: str, runs: int, time_limit: float, methods: list[str]) -> list[dict]:
    problem, options, _ = load_scene(EXAMPLES / f"{name}.yaml")
    checker = PathChecker(problem.mechanism)
    rng = np.random.default_rng(2026)
    problems = [problem] + [perturbed(problem, rng) for _ in range(runs - 1)]
    t0 = time.perf_counter()
    results, setups = {}, {}
    for label, compiled in (("manipla compiled", True), ("manipla interpreted", False)):
        opts = replace(options, compiled=compiled)
        first = plan_closed_chain(problems[0], opts)  # builds (or loads) the solver once
        setups[label] = (first.stats.setup_time, first.stats.solver)
        results[label] = []
        for p in problems:
            r = plan_closed_chain(p, opts)
            entry = {"success": r.success, "cpu": r.stats.cpu_time}
            if r.success:
                entry.update(score(p, r.path(np.linspace(0, 1, 1000)), checker))
            results[label].append(entry)
    for method in methods:
        results[method] = []
        for seed, p in enumerate(problems):
            r = plan_ompl(p, method, seed, time_limit=time_limit)
            entry = {"success": r["success"], "cpu": r["cpu_time"]}
            if r["success"]:
                entry.update(score(p, resample(r["Q"], 1000), checker))
            results[method].append(entry)
            print(f"  {name} {method} run {seed}: {r['status']} {r['cpu_time']:.2f} s", file=sys.stderr)
    rows = [summarise(name, method, entries) for method, entries in results.items()]
    for row in rows:
        if row["method"] in setups:
            row["setup"], row["solver"] = setups[row["method"]]
    print(f"  {name}: {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return rows


def summarise(scenario: str, method: str, entries: list[dict]) -> dict:
    ok = [e for e in entries if e["success"]]
    cpu = np.array([e["cpu"] for e in ok]) if ok else np.array([np.nan])
    row = {"scenario": scenario, "method": method, "success": f"{len(ok)}/{len(entries)}",
           "cpu_median": float(np.median(cpu)), "cpu_p90": float(np.percentile(cpu, 90))}
    for key, agg in [("length", np.median), ("S2", np.median), ("acc_proxy", np.median),
                     ("dense_residual", np.max), ("dense_clearance", np.min), ("tracking_J", np.median)]:
        row[key] = float(agg([e[key] for e in ok])) if ok else float("nan")
    return row


def table(rows: list[dict]) -> str:
    head = ("| scenario | method | success | CPU median / p90 (s) | length | S2 | acc proxy | "
            "dense res (max) | dense clr (min, m) | J (median) |")
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        setup = f" (+{r['setup']:.2f} set-up)" if "setup" in r else ""
        lines.append(f"| {r['scenario']} | {r['method']} | {r['success']} | {r['cpu_median']:.3f} / "
                     f"{r['cpu_p90']:.3f}{setup} | {r['length']:.2f} | {r['S2']:.2e} | {r['acc_proxy']:.1f} | "
                     f"{r['dense_residual']:.1e} | {r['dense_clearance']:.4f} | {r['tracking_J']:.4f} |")
    return "\n".join(lines)


def ratios(rows: list[dict]) -> str:
    lines = ["| scenario | vs method | CPU median ratio (manipla compiled / OMPL) | S2 ratio | acc proxy ratio | J ratio |",
             "|---|---|---|---|---|---|"]
    ours = {r["scenario"]: r for r in rows if r["method"] == "manipla compiled"}
    for r in rows:
        if r["method"].startswith("manipla"):
            continue
        m = ours[r["scenario"]]
        lines.append(f"| {r['scenario']} | {r['method']} | {m['cpu_median'] / r['cpu_median']:.3f} | "
                     f"{m['S2'] / r['S2']:.4f} | {m['acc_proxy'] / r['acc_proxy']:.4f} | "
                     f"{m['tracking_J'] / r['tracking_J']:.3f} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--scenarios", nargs="+", default=SCENARIOS, choices=SCENARIOS)
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=list(METHODS))
    parser.add_argument("--time-limit", type=float, default=20.0, help="OMPL seconds per query")
    args = parser.parse_args()
    rows = []
    for name in args.scenarios:
        rows += run_scenario(name, args.runs, args.time_limit, args.methods)
    print(table(rows))
    print()
    print(ratios(rows))


if __name__ == "__main__":
    main()
