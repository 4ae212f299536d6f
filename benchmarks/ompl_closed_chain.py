"""OMPL's constrained sampling-based planners on a manipla closed-chain problem.

The baseline for the side-by-side benchmark: the closure h(q) = 0 of the
mechanism becomes an OMPL constraint with its analytic Jacobian (OMPL's
numerical one would cost nq extra evaluations per Newton step), the
clearances of the sphere model become the state validity checker, and OMPL's
projected or atlas state space keeps every state and motion on the manifold.
Tolerance 1e-4, delta 0.05 and lambda 2 are OMPL's defaults, as in its
constrained planning demos. OMPL (BSD) is used through its PyPI bindings;
nothing of its source is copied here.

    python benchmarks/ompl_closed_chain.py
"""

from __future__ import annotations

import multiprocessing
import time

import casadi as ca
import numpy as np
import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou

METHODS = {
    "projected_rrtconnect": (ob.ProjectedStateSpace, og.RRTConnect),
    "projected_bkpiece1": (ob.ProjectedStateSpace, og.BKPIECE1),
    "atlas_rrtconnect": (ob.AtlasStateSpace, og.RRTConnect),
}
TOLERANCE = 1e-4  # projection tolerance on ‖h‖
DELTA = 0.05  # geodesic step
LAMBDA = 2.0  # bound on geodesic length / distance
RESOLUTION = 0.005  # validity-checking resolution, a fraction of the space extent


class Buffered:
    """A function of q, evaluated by CasADi straight into numpy arrays.

    OMPL calls back 10⁴–10⁵ times per query. An ordinary CasADi call converts
    its argument and results every time (≈ 25 µs here); a FunctionBuffer
    reads and writes fixed arrays (≈ 3 µs), so the Python callbacks stay a
    small part of the cost.
    """

    def __init__(self, nq: int, outputs):
        q = ca.SX.sym("q", nq)
        expressions = [ca.densify(e) for e in outputs(q)]
        self.q = np.zeros(nq)
        self.out = [np.zeros(e.numel()) for e in expressions]
        self._buffer, self._evaluate = ca.Function("f", [q], expressions).buffer()
        self._buffer.set_arg(0, memoryview(self.q))
        for i, out in enumerate(self.out):
            self._buffer.set_res(i, memoryview(out))

    def __call__(self, q) -> list[np.ndarray]:
        self.q[:] = q
        self._evaluate()
        return self.out


class ClosureConstraint(ob.Constraint):
    """The mechanism's closure h(q) = 0 (n_closure rows) in ℝ^nq."""

    def __init__(self, mechanism, tolerance: float = TOLERANCE):
        super().__init__(mechanism.nq, mechanism.n_closure, tolerance)
        self._h = Buffered(mechanism.nq, lambda q: [mechanism.closure_fn(q)])
        self._J = Buffered(mechanism.nq, lambda q: [mechanism.closure_jac_fn(q)[1]])
        self._shape = (mechanism.n_closure, mechanism.nq)

    def function(self, x, out):
        out[:] = self._h(x)[0]

    def jacobian(self, x, out):
        out[:, :] = self._J(x)[0].reshape(self._shape, order="F")  # CasADi is column-major


def validity_checker(mechanism):
    """q ↦ within the joint limits and every sphere clears every obstacle.

    The limits are checked here too because a projection may leave the box
    that the ambient space's bounds describe.
    """
    lower, upper = mechanism.lower, mechanism.upper
    min_clearance = Buffered(mechanism.nq, lambda q: [ca.mmin(mechanism.clearances_fn(q))])

    def valid(q: np.ndarray) -> bool:
        if np.any(q < lower) or np.any(q > upper):
            return False
        return bool(min_clearance(q)[0][0] >= 0.0)

    return valid


def state_checker(valid, n: int):
    """The validity checker on OMPL states (the bindings index a state; no buffer view)."""
    q = np.zeros(n)

    def check(state) -> bool:
        for i in range(n):
            q[i] = state[i]
        return valid(q)

    return check


def ambient_space(mechanism) -> ob.RealVectorStateSpace:
    """Joint space ℝ^nq bounded by the joint limits."""
    space = ob.RealVectorStateSpace(mechanism.nq)
    bounds = ob.RealVectorBounds(mechanism.nq)
    for i, (lo, hi) in enumerate(zip(mechanism.lower, mechanism.upper)):
        bounds.setLow(i, float(lo))
        bounds.setHigh(i, float(hi))
    space.setBounds(bounds)
    return space


def make_state(space, q: np.ndarray):
    state = space.allocState()
    state.copy([float(v) for v in q])
    return state


def simple_setup(problem, method: str, valid) -> og.SimpleSetup:
    """Constrained space, start, goal and planner, set up.

    BKPIECE1 uses the default projection that the constrained space wraps
    from ℝ^nq (OMPL's random linear projection), as the demos do.
    """
    space_type, planner_type = METHODS[method]
    m = problem.mechanism
    space = space_type(ambient_space(m), ClosureConstraint(m))
    space.setDelta(DELTA)
    space.setLambda(LAMBDA)
    si = ob.ConstrainedSpaceInformation(space)
    si.setStateValidityCheckingResolution(RESOLUTION)
    ss = og.SimpleSetup(si)
    ss.setStateValidityChecker(state_checker(valid, m.nq))
    start, goal = make_state(space, problem.q_start), make_state(space, problem.q_goal)
    if isinstance(space, ob.AtlasStateSpace):
        # As in OMPL's demos: charts at both ends, so the atlas covers them.
        space.anchorChart(start)
        space.anchorChart(goal)
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(planner_type(si))
    ss.setup()
    return ss


def values(state, n: int) -> list[float]:
    return [state[i] for i in range(n)]


def executed_path(si, path: og.PathGeometric, n: int) -> tuple[np.ndarray, int]:
    """The path as executed: every segment along the geodesic OMPL validated.

    A geodesic on a constrained space depends on its direction, and BKPIECE1
    checks the motions of its goal tree outwards from the goal, against the
    path's direction, so interpolating them forwards (as path.interpolate()
    does) can run through an obstacle. A segment whose forward geodesic is
    invalid is traversed backwards along the reverse one instead. Returns
    the waypoints and the number of such segments. Interpolation repeats the
    vertex where two geodesics meet; the repeat moves nothing, so it is
    dropped.
    """
    rows, reversed_segments = [], 0
    states = path.getStates()
    for a, b in zip(states[:-1], states[1:]):
        forward = si.checkMotion(a, b)
        segment = og.PathGeometric(si, a, b) if forward else og.PathGeometric(si, b, a)
        segment.interpolate()  # geodesic states ≤ delta apart
        if not forward:
            segment.reverse()
            reversed_segments += 1
        rows += [values(s, n) for s in segment.getStates()]
    Q = np.array(rows).reshape(-1, n)
    return Q[np.r_[True, np.any(Q[1:] != Q[:-1], axis=1)]], reversed_segments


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
        return {"success": False, "Q": np.zeros((0, problem.mechanism.nq)), "cpu_time": float("nan"),
                "status": f"crashed (exit code {child.exitcode})"}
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
            print(f"{method:21s} seed {seed}  success {r['success']!s:5s}  cpu {r['cpu_time']:5.2f} s  "
                  f"waypoints {len(Q):4d}  max ‖h‖ {residual:.1e}  "
                  f"min clearance {1000 * clearance:5.1f} mm  ({r['status']})")


if __name__ == "__main__":
    main()
