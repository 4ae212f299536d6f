"""OMPL's constrained sampling-based planners on a manipla closed-chain problem.

The baseline for the side-by-side benchmark: the closure h(q) = 0 of the
mechanism becomes an OMPL constraint with its analytic Jacobian (OMPL's
numerical one would cost nq extra evaluations per Newton step), the
clearances of the sphere model become the state validity checker, and OMPL's
projected or atlas state space keeps every state and motion on the manifold.
Tolerance 1e-4, delta 0.05 and lambda 2 are OMPL's defaults, as in its
constrained planning demos. OMPL (BSD) is used through its PyPI bindings;
nothing of its source is copied here. The constraint, validity checker and
space set-up live in manipla.chain.sampling (the planner's own fallback for
its initial path); this file runs them as a baseline, one process per query.

    python benchmarks/ompl_closed_chain.py
"""

from __future__ import annotations

import multiprocessing
import time

import numpy as np
import ompl.base as ob
import ompl.util as ou

from manipla.chain.sampling import METHODS, executed_path, simple_setup, validity_checker  # noqa: F401


def plan_here(problem, method: str, seed: int, time_limit: float, simplify: bool) -> dict:
    """One query in this process; reproducible only if OMPL drew no random number yet."""
    ou.setLogLevel(ou.LOG_WARN)
    ou.RNG.setSeed(seed + 1)  # OMPL rejects seed 0
    if ou.RNG.getSeed() != seed + 1:
        raise RuntimeError("OMPL's seed is already fixed in this process")
    n = problem.mechanism.nq
    t0 = time.process_time()
    valid = validity_checker(problem.mechanism)
    ss = simple_setup(problem, method, valid)
    status = ss.solve(time_limit)
    success = status == ob.PlannerStatus.PlannerStatusType.EXACT_SOLUTION
    Q = np.zeros((0, n))
    text = status.asString()
    if success:
        if simplify:
            ss.simplifySolution()  # no duration: simplify until nothing improves
        Q, reversed_segments = executed_path(ss.getSpaceInformation(), ss.getSolutionPath(), n)
        if reversed_segments:
            text += f" ({reversed_segments} segment(s) run along the reverse geodesic)"
        if not all(valid(q) for q in Q):
            success, text = False, text + "; the interpolated path is invalid"
    cpu_time = time.process_time() - t0
    return {"success": bool(success), "Q": Q, "cpu_time": cpu_time, "status": text}


def _child(conn, *args) -> None:
    try:
        conn.send(plan_here(*args))
    except Exception as error:  # report, do not hang the parent
        conn.send(error)


def plan_ompl(problem, method: str, seed: int, time_limit: float = 10.0, simplify: bool = True) -> dict:
    """Plan start → goal with one of METHODS in a fresh (forked) process.

    OMPL's seed is process-wide and can be set only before its first random
    number, so a fresh process per query is what makes (method, seed) give
    the same path whatever ran before. cpu_time is the child's process time
    for everything per query: spaces, setup, solve, simplification and
    interpolation. Q holds the simplified path interpolated along the
    constrained space's geodesics (consecutive states ≤ delta apart), empty
    unless OMPL found an exact solution; success also needs every waypoint
    valid. OMPL is seeded with seed + 1, as it rejects 0.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; one of {sorted(METHODS)}")
    ctx = multiprocessing.get_context("fork")  # the child inherits problem, no pickling
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_child, args=(send, problem, method, seed, time_limit, simplify))
    child.start()
    send.close()
    try:
        result = receive.recv()
    except EOFError:
        result = None
    child.join()
    if isinstance(result, Exception):
        raise result
    if result is None:
        return {
            "success": False,
            "Q": np.zeros((0, problem.mechanism.nq)),
            "cpu_time": float("nan"),
            "status": f"crashed (exit code {child.exitcode})",
        }
    return result


def main() -> None:
    from manipla.chain import load_scene

    problem, _, _ = load_scene("examples/chain/beam_over_box.yaml")
    m = problem.mechanism
    for method in METHODS:
        for seed in range(3):
            r = plan_ompl(problem, method, seed)
            Q = r["Q"]
            residual = max((np.linalg.norm(m.closure(q)) for q in Q), default=np.nan)
            clearance = min((np.asarray(m.clearances_fn(q)).min() for q in Q), default=np.nan)
            print(
                f"{method:21s} seed {seed}  success {r['success']!s:5s}  cpu {r['cpu_time']:5.2f} s  "
                f"waypoints {len(Q):4d}  max ‖h‖ {residual:.1e}  "
                f"min clearance {1000 * clearance:5.1f} mm  ({r['status']})"
            )


if __name__ == "__main__":
    main()
