"""OMPL's constrained sampling-based planners on a manipla closed-chain problem.

The baseline for the side-by-side benchmark: the closure h(q) = 0 of the
mechanism becomes an OMPL constraint (CasADi's analytic Jacobian, since the
numerical one costs nq extra evaluations per Newton step), the clearances of
the sphere model become the state validity checker, and OMPL's projection
or atlas state space keeps every state and every motion on the manifold.
OMPL (BSD) is used through its PyPI Python bindings; nothing of its source is
copied here.

    python benchmarks/ompl_closed_chain.py
"""

from __future__ import annotations

import time

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou

METHODS = {
    "projected_rrtconnect": (ob.ProjectedStateSpace, og.RRTConnect),
    "projected_bkpiece1": (ob.ProjectedStateSpace, og.BKPIECE1),
    "atlas_rrtconnect": (ob.AtlasStateSpace, og.RRTConnect),
}
TOLERANCE = 1e-4  # OMPL's default projection tolerance on ‖h‖
DELTA = 0.05  # OMPL's default geodesic step
LAMBDA = 2.0  # OMPL's default bound on geodesic length / distance
RESOLUTION = 0.005  # validity-checking resolution, a fraction of the space extent


class ClosureConstraint(ob.Constraint):
    """The mechanism's closure h(q) = 0 with its analytic Jacobian.

    OMPL asks for h and then J at the same point in every Newton step of its
    projection, so the pair is computed once per point and kept.
    """

    def __init__(self, mechanism, tolerance: float = TOLERANCE):
        super().__init__(mechanism.nq, mechanism.n_closure, tolerance)
        self._closure_jac = mechanism.closure_jac_fn
        self._x = None
        self._h = self._J = None

    def _evaluate(self, x: np.ndarray) -> None:
        if self._x is None or not np.array_equal(x, self._x):
            h, J = self._closure_jac(x)
            self._x, self._h, self._J = np.array(x), np.asarray(h).ravel(), np.asarray(J)

    def function(self, x, out):
        self._evaluate(x)
        out[:] = self._h

    def jacobian(self, x, out):
        self._evaluate(x)
        out[:, :] = self._J


def state_values(state, n: int) -> np.ndarray:
    """The joint vector of an OMPL state (the bindings index it, no buffer view)."""
    return np.fromiter((state[i] for i in range(n)), float, n)


def validity_checker(mechanism):
    """Valid iff within the joint limits and every sphere clears every obstacle.

    The limits are checked too because a projection may leave the box that
    the ambient space's bounds describe.
    """
    clearances, lower, upper, n = mechanism.clearances_fn, mechanism.lower, mechanism.upper, mechanism.nq

    def valid(state) -> bool:
        q = state_values(state, n)
        if np.any(q < lower) or np.any(q > upper):
            return False
        return bool(np.asarray(clearances(q)).min() >= 0.0)

    return valid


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


def setup(problem, method: str) -> tuple[og.SimpleSetup, ob.ConstrainedStateSpace]:
    """SimpleSetup on the constrained space, with start, goal and planner set."""
    space_type, planner_type = METHODS[method]
    m = problem.mechanism
    constraint = ClosureConstraint(m)
    space = space_type(ambient_space(m), constraint)
    space.setDelta(DELTA)
    space.setLambda(LAMBDA)
    si = ob.ConstrainedSpaceInformation(space)
    si.setStateValidityCheckingResolution(RESOLUTION)
    ss = og.SimpleSetup(si)
    ss.setStateValidityChecker(validity_checker(m))
    start, goal = make_state(space, problem.q_start), make_state(space, problem.q_goal)
    if isinstance(space, ob.AtlasStateSpace):
        # As in OMPL's demos: charts at both ends, so the atlas grows from each.
        space.anchorChart(start)
        space.anchorChart(goal)
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(planner_type(si))
    ss.setup()
    return ss, space


def path_matrix(path: og.PathGeometric, n: int) -> np.ndarray:
    return np.array([state_values(s, n) for s in path.getStates()]).reshape(-1, n)


def plan_ompl(problem, method: str, seed: int, time_limit: float = 10.0, simplify: bool = True) -> dict:
    """Plan start → goal with one of METHODS; the path as OMPL would execute it.

    cpu_time covers everything per query (building the spaces, setup, solve,
    simplification, interpolation), so it compares with a planner that is
    handed the problem cold. Q is the simplified path interpolated along the
    constrained space's geodesics, consecutive states ≤ delta apart.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; one of {sorted(METHODS)}")
    ou.setLogLevel(ou.LOG_WARN)
    ou.RNG.setSeed(seed)
    n = problem.mechanism.nq
    t0 = time.process_time()
    ss, _ = setup(problem, method)
    status = ss.solve(time_limit)
    success = status == ob.PlannerStatus.PlannerStatusType.EXACT_SOLUTION
    Q = np.zeros((0, n))
    if success:
        path = ss.getSolutionPath()
        if simplify:
            og.PathSimplifier(ss.getSpaceInformation()).simplifyMax(path)
        path.interpolate()
        Q = path_matrix(path, n)
    cpu_time = time.process_time() - t0
    return {"success": bool(success), "Q": Q, "cpu_time": cpu_time, "status": status.asString()}


def main() -> None:
    from manipla.chain import load_scene

    problem, _, _ = load_scene("examples/chain/beam_over_box.yaml")
    m = problem.mechanism
    for method in METHODS:
        for seed in range(3):
            r = plan_ompl(problem, method, seed)
            Q = r["Q"]
            if len(Q):
                residual = max(np.linalg.norm(m.closure(q)) for q in Q)
                clearance = min(np.asarray(m.clearances_fn(q)).min() for q in Q)
            else:
                residual = clearance = float("nan")
            print(f"{method:22s} seed {seed}  success {r['success']!s:5s}  "
                  f"cpu {r['cpu_time']:6.2f} s  waypoints {len(Q):4d}  "
                  f"max ‖h‖ {residual:.1e}  min clearance {clearance * 1000:6.2f} mm  ({r['status']})")


if __name__ == "__main__":
    main()
