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

`--suite generated` plans instead the seeded scenes of
manipla.chain.generated (walls of 1–8 cm, a second box, goals tilted up to
25°, 5- and 6-DOF arms), one query each, by manipla (interpreted) and the
OMPL methods; it prints the success count and the CPU per scene of each, by
arm, and every scene that manipla did not plan, with OMPL's verdict on it.
A manipla plan counts only if the independent checker finds it closed
(≤ 1e-9) and clear (≥ 0) at 1000 samples. `--witness FILE` writes, per
scene, its digest and what OMPL found (the feasibility witness of the
test suite's scenes, tests/chain/data/generated_witnessed.json):

    python benchmarks/closed_chain.py --suite generated --scenes 40 [--methods projected_bkpiece1]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")  # CPU time: no idle BLAS/MUMPS threads on either side
sys.path.insert(0, str(Path(__file__).parent))
from ompl_closed_chain import METHODS, plan_ompl  # noqa: E402

from manipla.chain import load_scene, plan_closed_chain, scene_from_dict  # noqa: E402
from manipla.chain.checker import PathChecker  # noqa: E402
from manipla.chain.generated import generated_scene  # noqa: E402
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
            if err[0] < 1e-9 and min_clearance(m, Q)[0] > 0.005 and np.all(Q[0] >= m.lower) and np.all(Q[0] <= m.upper):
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
    row = {
        "scenario": scenario,
        "method": method,
        "success": f"{len(ok)}/{len(entries)}",
        "cpu_median": float(np.median(cpu)),
        "cpu_p90": float(np.percentile(cpu, 90)),
    }
    for key, agg in [
        ("length", np.median),
        ("S2", np.median),
        ("acc_proxy", np.median),
        ("dense_residual", np.max),
        ("dense_clearance", np.min),
        ("tracking_J", np.median),
    ]:
        row[key] = float(agg([e[key] for e in ok])) if ok else float("nan")
    return row


def table(rows: list[dict]) -> str:
    head = (
        "| scenario | method | success | CPU median / p90 (s) | length | S2 | acc proxy | "
        "dense res (max) | dense clr (min, m) | J (median) |"
    )
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        setup = f" (+{r['setup']:.2f} set-up)" if "setup" in r else ""
        lines.append(
            f"| {r['scenario']} | {r['method']} | {r['success']} | {r['cpu_median']:.3f} / "
            f"{r['cpu_p90']:.3f}{setup} | {r['length']:.2f} | {r['S2']:.2e} | {r['acc_proxy']:.1f} | "
            f"{r['dense_residual']:.1e} | {r['dense_clearance']:.4f} | {r['tracking_J']:.4f} |"
        )
    return "\n".join(lines)


def ratios(rows: list[dict]) -> str:
    lines = [
        "| scenario | vs method | CPU median ratio (manipla compiled / OMPL) | S2 ratio | acc proxy ratio | J ratio |",
        "|---|---|---|---|---|---|",
    ]
    ours = {r["scenario"]: r for r in rows if r["method"] == "manipla compiled"}
    for r in rows:
        if r["method"].startswith("manipla"):
            continue
        m = ours[r["scenario"]]
        lines.append(
            f"| {r['scenario']} | {r['method']} | {m['cpu_median'] / r['cpu_median']:.3f} | "
            f"{m['S2'] / r['S2']:.4f} | {m['acc_proxy'] / r['acc_proxy']:.4f} | "
            f"{m['tracking_J'] / r['tracking_J']:.3f} |"
        )
    return "\n".join(lines)


def scene_digest(scene: dict) -> str:
    """SHA-256 of the scene as canonical JSON: the witness is of this scene, not of a seed."""
    return hashlib.sha256(json.dumps(scene, sort_keys=True).encode()).hexdigest()


def plan_generated(seed: int, methods: list[str], time_limit: float) -> dict:
    """One generated scene by manipla and by each OMPL method: success, CPU, status."""
    scene = generated_scene(seed)
    problem, options, _ = scene_from_dict(scene)
    m = problem.mechanism
    row = {
        "seed": seed,
        "digest": scene_digest(scene),
        "dof": m.arms[0].robot.nq,
        "obstacles": len(m.obstacles) - 1,
        "tilt_deg": scene["goal"]["object"]["rpy_deg"][0],
    }
    r = plan_closed_chain(problem, options)
    ok = r.success
    if ok:
        report = PathChecker(m).check(r.path(np.linspace(0, 1, 1000)), problem.q_start, problem.q_goal)
        ok = report.ok()
    row["manipla"] = {
        "success": bool(ok),
        "cpu": r.stats.cpu_time,
        "initial_path": r.stats.initial_path,
        "status": r.status if ok or not r.success else "check_failed",
        "reason": r.reason,
    }
    for method in methods:
        o = plan_ompl(problem, method, seed, time_limit=time_limit)
        row[method] = {"success": o["success"], "cpu": o["cpu_time"], "status": o["status"]}
    print(
        f"  seed {seed} ({row['dof']}-DOF): manipla {row['manipla']['status']} {r.stats.cpu_time:.2f} s "
        f"({r.stats.initial_path}); " + ", ".join(f"{k} {row[k]['cpu']:.2f} s" for k in methods),
        file=sys.stderr,
    )
    return row


def suite_table(rows: list[dict], methods: list[str]) -> str:
    lines = ["| arms | method | success | CPU per scene median / p90 / max (s) |", "|---|---|---|---|"]
    for dof in sorted({r["dof"] for r in rows}):
        group = [r for r in rows if r["dof"] == dof]
        for method in ["manipla", *methods]:
            cpu = np.array([r[method]["cpu"] for r in group if r[method]["success"]] or [np.nan])
            ok = sum(r[method]["success"] for r in group)
            lines.append(
                f"| {dof}-DOF | {method} | {ok}/{len(group)} | {np.median(cpu):.2f} / "
                f"{np.percentile(cpu, 90):.2f} / {cpu.max():.2f} |"
            )
    failed = [r for r in rows if not r["manipla"]["success"]]
    for r in failed:
        verdicts = ", ".join(f"{k}: {r[k]['status']}" for k in methods)
        lines.append(f"\nseed {r['seed']}: manipla {r['manipla']['status']}: {r['manipla']['reason']} ({verdicts})")
    return "\n".join(lines)


def run_suite(args) -> None:
    seeds = args.seeds or range(args.first, args.first + args.scenes)
    rows = [plan_generated(seed, args.methods, args.time_limit) for seed in seeds]
    print(suite_table(rows, args.methods))
    if args.witness:
        witnessed = [
            {
                "seed": r["seed"],
                "digest": r["digest"],
                "dof": r["dof"],
                "obstacles": r["obstacles"],
                "tilt_deg": r["tilt_deg"],
                "ompl": {k: {"success": r[k]["success"], "cpu": round(r[k]["cpu"], 3)} for k in args.methods},
            }
            for r in rows
        ]
        Path(args.witness).write_text(json.dumps(witnessed, indent=1) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--scenarios", nargs="+", default=SCENARIOS, choices=SCENARIOS)
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=list(METHODS))
    parser.add_argument("--time-limit", type=float, default=20.0, help="OMPL seconds per query")
    parser.add_argument(
        "--suite",
        choices=["scenarios", "generated"],
        default="scenarios",
        help="the shipped scenarios with perturbed ends, or the seeded generated scenes",
    )
    parser.add_argument("--scenes", type=int, default=40, help="with --suite generated: how many seeds")
    parser.add_argument("--first", type=int, default=0, help="with --suite generated: the first seed")
    parser.add_argument("--seeds", type=int, nargs="+", help="with --suite generated: these seeds instead")
    parser.add_argument("--witness", metavar="FILE", help="with --suite generated: write OMPL's verdicts as JSON")
    args = parser.parse_args()
    if args.suite == "generated":
        run_suite(args)
        return
    rows = []
    for name in args.scenarios:
        rows += run_scenario(name, args.runs, args.time_limit, args.methods)
    print(table(rows))
    print()
    print(ratios(rows))


if __name__ == "__main__":
    main()
