"""The main demonstration: solve a random cube, then carry a beam over a box.

The cube is solved by the two-phase solver and shown before and after; the
closed chain is the reference scenario beam_over_box (two 5-DOF arms carry a
1 m beam over a box), planned, checked independently, and drawn.
"""

from __future__ import annotations

import json
import time

from pathlib import Path

from manipla.cube import Cube, solve
from manipla.cube import tables as cube_tables
from manipla.cube.net import text_net


def main(seed: int | None = None, as_json: bool = False) -> int:
    seed = time.time_ns() % 2**32 if seed is None else seed
    t0 = time.perf_counter()
    folder = cube_tables.load(progress=not as_json)
    load_s = time.perf_counter() - t0
    cube = Cube.random(seed)
    solution = solve(cube, max_length=20, timeout=10.0, threads=1)
    solved = cube.apply(solution.moves or ())
    chain = closed_chain_demo()
    ok = solved.is_solved and chain.get("status") in ("success", "skipped")
    if as_json:
        print(json.dumps({"seed": seed, "facelets": cube.facelets, "tables": str(folder), "load_s": load_s,
                          **solution.to_dict(), "closed_chain": chain}, indent=2))
        return 0 if ok else 1
    print(f"random cube (seed {seed}):  {cube.facelets}\n")
    print(text_net(cube))
    print(f"\nsolution ({solution.length} moves HTM, {solution.qtm} QTM): {solution}")
    print(f"tables ready in {load_s * 1000:.0f} ms ({folder}); search {solution.time_s * 1000:.2f} ms, {solution.nodes} nodes, one thread\n")
    print("after the solution:\n")
    print(text_net(solved))
    print(f"\nsolved: {solved.is_solved}")
    print("\nclosed chain: two 5-DOF arms carry a 1 m beam over a box (examples/chain/beam_over_box.yaml)")
    if chain["status"] == "skipped":
        print(f"  skipped: {chain['reason']}")
    else:
        print(f"  {chain['status']}: IPOPT {chain['iterations']} iterations, {chain['cpu_time']:.2f} s CPU; "
              f"executed path closed to {chain['dense_residual']:.1e}, clearance ≥ "
              f"{chain['dense_clearance'] * 1000:.1f} mm (checked by Pinocchio + coal); "
              f"time-scaled to {chain['duration']:.2f} s")
        print(f"  picture: {chain['picture']}")
    return 0 if ok else 1


def closed_chain_demo(out_dir: Path = Path("demo-out")) -> dict:
    """Plan, check, time-scale and draw the reference closed-chain scenario."""
    scene = Path(__file__).resolve().parents[2] / "examples" / "chain" / "beam_over_box.yaml"
    if not scene.is_file():
        return {"status": "skipped", "reason": "examples/ not found (installed without the repository)"}
    import numpy as np

    from manipla.chain import load_scene, plan_closed_chain
    from manipla.chain.checker import PathChecker
    from manipla.chain.plot import plot_plan
    from manipla.chain.timing import time_scale

    problem, options, _ = load_scene(scene)
    result = plan_closed_chain(problem, options)
    if not result.success:
        return {"status": result.status, "reason": result.reason}
    Q = result.path(np.linspace(0.0, 1.0, 1000))
    report = PathChecker(problem.mechanism).check(Q, problem.q_start, problem.q_goal)
    out_dir.mkdir(exist_ok=True)
    picture = plot_plan(problem, result, out_dir / "beam_over_box.png")
    return {"status": result.status if report.ok() else "check_failed", "iterations": result.stats.iterations,
            "cpu_time": result.stats.cpu_time, "dense_residual": report.max_closure_residual,
            "dense_clearance": report.min_clearance, "duration": time_scale(result.path).duration,
            "picture": str(picture)}
