"""A sampling-based constrained planner for the closed chain: OMPL's projected state space.

The fallback of the initial path (and the benchmark's baseline): the closure
h(q) = 0 becomes an OMPL constraint with its analytic Jacobian, the sphere
clearances the state validity checker, and OMPL's projected (or atlas)
state space keeps every state and motion on the manifold. Tolerance 1e-4,
delta 0.05 and lambda 2 are OMPL's defaults, as in its constrained planning
demos. OMPL (BSD) is used through its PyPI bindings; nothing of its source
is copied here.

Kavraki, Kingston, Moll: "Exploring implicit spaces for constrained
sampling-based planning", IJRR 38(10–11), 2019.
"""

from __future__ import annotations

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
_seeded = False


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
        # CasADi's stub asks for the size in bytes too; its binding takes it from the buffer (and refuses a third
        # argument), so the stub is overridden on these two calls.
        self._buffer.set_arg(0, self.q.data)  # type: ignore[call-arg]
        for i, out in enumerate(self.out):
            self._buffer.set_res(i, out.data)  # type: ignore[call-arg]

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


def validity_checker(mechanism, margin: float = 0.0):
    """q ↦ within the joint limits and every sphere clears every obstacle by margin.

    The limits are checked here too because a projection may leave the box
    that the ambient space's bounds describe.
    """
    lower, upper = mechanism.lower, mechanism.upper
    min_clearance = Buffered(mechanism.nq, lambda q: [ca.mmin(mechanism.clearances_fn(q))])

    def valid(q: np.ndarray) -> bool:
        if np.any(q < lower) or np.any(q > upper):
            return False
        return bool(min_clearance(q)[0][0] >= margin)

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


def sampled_path(
    mechanism,
    q_start: np.ndarray,
    q_goal: np.ndarray,
    margin: float,
    time_limit: float,
    method: str = "projected_bkpiece1",
    seed: int = 1,
) -> tuple[np.ndarray | None, str]:
    """A collision-free (clearance ≥ margin) path on h = 0 in this process, or None.

    Returns the simplified path's waypoints along the geodesics OMPL
    validated (consecutive states ≤ delta apart) and OMPL's status. OMPL's
    seed is process-wide and can be set only before its first random
    number: it is set on the first call, so a process's first query is
    reproducible and later ones differ.
    """
    global _seeded
    from types import SimpleNamespace

    ou.setLogLevel(ou.LOG_WARN)
    if not _seeded:
        ou.RNG.setSeed(seed)
        _seeded = True
    valid = validity_checker(mechanism, margin)
    problem = SimpleNamespace(mechanism=mechanism, q_start=q_start, q_goal=q_goal)
    ss = simple_setup(problem, method, valid)
    status = ss.solve(time_limit)
    if status != ob.PlannerStatus.PlannerStatusType.EXACT_SOLUTION:
        return None, status.asString()
    ss.simplifySolution()
    Q, _ = executed_path(ss.getSpaceInformation(), ss.getSolutionPath(), mechanism.nq)
    return Q, status.asString()
