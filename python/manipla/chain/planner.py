"""plan_closed_chain: initial path, Ritz NLP, dense check, refinement.

The executed path is the spline projected onto the closure manifold at
every evaluation (a minimum-norm Newton step, converged to 1e-13), so
closure holds everywhere by construction; the size of that correction is
reported. Clearance is enforced at collocation points and then checked on
the executed path at dense samples; where the check fails, collocation
points are added there and the problem is solved again. When the NLP
fails from the desired path or a detour, it is solved once more from
OMPL's constrained path (`initial.sampled_initial_path`), so every initial
path the cascade can give is refined before the plan is given up.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from ..core import Status
from . import bspline
from .clock import cpu_time
from .initial import InitialPath, Source, initial_path, min_clearance, sampled_initial_path
from .mechanism import Mechanism
from .compiled import library_path
from .nlp import RitzNLP, Transcription, key_parts
from ..robots.transforms import interpolate_pose, pose_interpolator

CLOSURE_TOLERANCE = 1e-6  # start/goal residual accepted (then projected exactly)
INITIAL_POINTS = 51  # configurations of the initial path


@dataclass
class ClosedChainProblem:
    """What to plan: mechanism, closed start and goal, desired object path."""

    mechanism: Mechanism
    q_start: np.ndarray
    q_goal: np.ndarray
    desired: Callable[[float], np.ndarray] | None = None  # s ↦ 4×4 object pose
    weights: np.ndarray = field(default_factory=lambda: np.array([1, 1, 1, 0.25, 0.25, 0.25]))

    def desired_pose(self, s: float) -> np.ndarray:
        if self.desired is not None:
            return self.desired(s)
        m = self.mechanism
        return interpolate_pose(m.object_pose(self.q_start), m.object_pose(self.q_goal), s)

    def desired_path(self) -> Callable[[float], np.ndarray]:
        """desired_pose as a function, the ends' object poses computed once (the same poses)."""
        if self.desired is not None:
            return self.desired
        m = self.mechanism
        return pose_interpolator(m.object_pose(self.q_start), m.object_pose(self.q_goal))


@dataclass
class ClosedChainPath:
    """The planned path: spline q(s), executed as its projection onto h = 0."""

    mechanism: Mechanism
    spline: bspline.CubicBSpline

    def __call__(self, s) -> np.ndarray:
        Q, _ = self.mechanism.project(self.spline(np.atleast_1d(s)))
        return Q


@dataclass
class PlanStats:
    # CPU seconds, all on one clock (chain.clock): the set-up and the initial path are parts of cpu_time
    setup_time: float = 0.0
    cpu_time: float = 0.0
    initial_path_time: float = 0.0
    iterations: int = 0
    ipopt_status: str = ""
    objective: float = float("nan")
    refinements: int = 0
    knot_residual: float = float("nan")
    spline_residual: float = float("nan")
    dense_residual: float = float("nan")
    max_correction: float = float("nan")
    min_clearance: float = float("nan")
    detour: list | None = None
    initial_path: str = ""  # where it came from: straight, detour or sampled
    initial_status: str = ""  # found, or the check its best try failed: closure, tracking, limits, clearance
    solver: str = ""  # how the NLP functions ran: interpreted, or the compiled library


@dataclass
class Violation:
    s: float
    kind: str  # "collision", "joint_limit", "closure"
    value: float


class ChainStatus(Status):
    """How a closed-chain plan ended."""

    SUCCESS = "success"
    INVALID_START = "invalid_start"  # the start configuration cannot be used (the reason says which check)
    INVALID_GOAL = "invalid_goal"
    NO_INITIAL_PATH = "no_initial_path"  # no admissible initial path for the NLP
    SOLVER_FAILED = "solver_failed"  # IPOPT did not converge
    PATH_INVALID = "path_invalid"  # the executed path breaks a dense check

    @classmethod
    def successes(cls) -> frozenset[Status]:
        return frozenset({cls.SUCCESS})


@dataclass
class ClosedChainResult:
    status: ChainStatus
    reason: str
    path: ClosedChainPath | None
    s: np.ndarray
    Q: np.ndarray
    stats: PlanStats
    violations: list[Violation] = field(default_factory=list)

    @property
    def success(self) -> bool:
        return self.status.ok

    def to_dict(self) -> dict:
        return {
            "status": self.status,
            "reason": self.reason,
            "stats": {
                k: None if isinstance(v, float) and not np.isfinite(v) else v for k, v in vars(self.stats).items()
            },  # JSON has no NaN: null
            "violations": [vars(v) for v in self.violations[:20]],
            "n_violations": len(self.violations),
            "control_points": None if self.path is None else self.path.spline.control_points.tolist(),
        }


@dataclass(frozen=True)
class PlannerOptions:
    intervals: int = 25
    quadrature: int = 2
    margin: float = 0.005
    smoothness_weight: float = 6e-5
    dense_per_interval: int = 40
    max_refinements: int = 3
    max_iter: int = 500
    compiled: bool = False  # C-compile the NLP functions (cached; 8–30 s CPU the first time)
    sampling_time: float = 5.0  # s of OMPL for the initial path when no detour works (0: none)


def plan_closed_chain(problem: ClosedChainProblem, options: PlannerOptions = PlannerOptions()) -> ClosedChainResult:
    """Plan a closed-chain path; never raises for an infeasible problem."""
    started = cpu_time()
    m, stats = problem.mechanism, PlanStats()
    empty = np.zeros((0, m.nq))
    checked = [_check_end(m, problem.q_start, "start"), _check_end(m, problem.q_goal, "goal")]
    for status, reason, _ in checked:
        if status:
            return ClosedChainResult(status, reason, None, np.zeros(0), empty, stats)
    q_start, q_goal = checked[0][2], checked[1][2]
    W = np.asarray(problem.weights, dtype=float)
    shape = _shape(options)
    if options.compiled and shape not in m.solver_cache and library_path(key_parts(m, shape)).is_file():
        _solver(m, shape, stats)  # cached: loaded now, so the initial path runs compiled too

    t0 = cpu_time()
    desired = problem.desired_path()
    init = initial_path(
        m, desired, q_start, q_goal, W, options.margin, INITIAL_POINTS, sampling_time=options.sampling_time
    )
    stats.initial_path_time = cpu_time() - t0
    stats.initial_path, stats.initial_status = init.source.value, init.status.value
    stats.detour = None if init.detour is None else [init.detour.direction.tolist(), init.detour.amplitude]
    if not init.admissible:
        C = bspline.fit(init.s, init.Q, options.intervals, q_start, q_goal)
        path = ClosedChainPath(m, bspline.CubicBSpline(C))
        s, Q, violations = _dense_check(m, path, options, stats)
        stats.cpu_time = cpu_time() - started
        return ClosedChainResult(
            ChainStatus.NO_INITIAL_PATH,
            f"no admissible initial path found: {init.reason}",
            path,
            s,
            Q,
            stats,
            violations,
        )

    result = _refine(problem, desired, init, options, stats, q_start, q_goal)
    if not result.success and init.source is not Source.SAMPLED and options.sampling_time > 0:
        result = _retry_from_sampled(problem, desired, result, options, q_start, q_goal)
    result.stats.cpu_time = cpu_time() - started
    return result


def _refine(
    problem: ClosedChainProblem,
    desired: Callable[[float], np.ndarray],
    init: InitialPath,
    options: PlannerOptions,
    stats: PlanStats,
    q_start: np.ndarray,
    q_goal: np.ndarray,
) -> ClosedChainResult:
    """The Ritz NLP from an admissible initial path, checked densely, refined where it collides."""
    m, W = problem.mechanism, np.asarray(problem.weights, dtype=float)
    C = bspline.fit(init.s, init.Q, options.intervals, q_start, q_goal)
    extra: tuple[float, ...] = ()
    end_clear = min_clearance(m, np.vstack([q_start, q_goal])).min()
    margin = min(options.margin, end_clear)
    while True:
        nlp = _solver(m, _shape(options, extra), stats)
        sol = nlp.solve(C, q_start, q_goal, [desired(si) for si in nlp.quad_s], W, margin)
        stats.iterations += sol.iterations
        stats.ipopt_status, stats.objective = sol.status, sol.objective
        C = sol.control_points
        path = ClosedChainPath(m, bspline.CubicBSpline(C))
        s, Q, violations = _dense_check(m, path, options, stats)
        collisions = [v.s for v in violations if v.kind == "collision"]
        if not sol.success or not collisions or stats.refinements >= options.max_refinements:
            break
        stats.refinements += 1
        step = 0.5 / (options.intervals * options.dense_per_interval)
        extra = tuple(
            np.unique(
                np.round(
                    np.concatenate([extra, *[np.array([c - step, c, c + step]) for c in collisions]]).clip(0, 1), 9
                )
            )
        )
    if not sol.success:
        return ClosedChainResult(
            ChainStatus.SOLVER_FAILED, f"IPOPT stopped: {sol.status}", path, s, Q, stats, violations
        )
    if violations:
        kinds = sorted({v.kind for v in violations})
        return ClosedChainResult(
            ChainStatus.PATH_INVALID,
            f"executed path violates: {', '.join(kinds)} at {len(violations)} of {s.size} samples",
            path,
            s,
            Q,
            stats,
            violations,
        )
    return ClosedChainResult(ChainStatus.SUCCESS, "", path, s, Q, stats)


def _retry_from_sampled(
    problem: ClosedChainProblem,
    desired: Callable[[float], np.ndarray],
    first: ClosedChainResult,
    options: PlannerOptions,
    q_start: np.ndarray,
    q_goal: np.ndarray,
) -> ClosedChainResult:
    """The NLP failed from the desired path or a detour: once more from OMPL's path.

    Returns the retry if it succeeds, else the first result with the retry's
    outcome added to its reason (and the first's statistics).
    """
    t0 = cpu_time()
    sampled, why = sampled_initial_path(
        problem.mechanism, q_start, q_goal, options.margin, options.sampling_time, INITIAL_POINTS
    )
    if sampled is None:
        first.reason += f"; no other initial path to refine: {why}"
        return first
    stats = replace(
        first.stats,
        iterations=0,
        refinements=0,
        initial_path=sampled.source.value,
        initial_status=sampled.status.value,
        detour=None,
        initial_path_time=first.stats.initial_path_time + cpu_time() - t0,
    )
    retry = _refine(problem, desired, sampled, options, stats, q_start, q_goal)
    if retry.success:
        return retry
    first.reason += f"; refined from OMPL's path instead: {retry.status} ({retry.reason})"
    return first


def _shape(options: PlannerOptions, extra: tuple[float, ...] = ()) -> Transcription:
    """The NLP's transcription for these options, with extra clearance points."""
    return Transcription(
        options.intervals,
        options.quadrature,
        extra,
        options.smoothness_weight,
        options.max_iter,
        compiled=options.compiled,
    )


def _solver(m: Mechanism, shape: Transcription, stats: PlanStats) -> RitzNLP:
    """One solver per (mechanism, shape), built once and reused."""
    cache = m.solver_cache
    if shape not in cache:
        cache[shape] = RitzNLP(m, shape)
        stats.setup_time += cache[shape].setup_time
    stats.solver = cache[shape].compile_note or "interpreted"
    return cache[shape]


def _check_end(m: Mechanism, q, which: str) -> tuple[ChainStatus | None, str, np.ndarray]:
    """(status, reason, projected q) — status None when the end is usable."""
    q = np.asarray(q, dtype=float)
    if q.shape != (m.nq,) or not np.all(np.isfinite(q)):
        return ChainStatus(f"invalid_{which}"), f"{which} must be {m.nq} finite joint values, got shape {q.shape}", q
    residual = float(np.linalg.norm(m.closure(q)))
    if residual > CLOSURE_TOLERANCE:
        return ChainStatus(f"invalid_{which}"), f"{which} does not close the chain (residual {residual:.2e})", q
    q = m.project(q[None, :])[0][0]
    outside = np.flatnonzero((q < m.lower - 1e-9) | (q > m.upper + 1e-9))
    if outside.size:
        return ChainStatus(f"invalid_{which}"), f"{which} violates the limits of joints {outside.tolist()}", q
    clear = float(min_clearance(m, q[None, :])[0])
    if clear < 0:
        return ChainStatus(f"invalid_{which}"), f"{which} is in collision (clearance {clear:.4f} m)", q
    return None, "", q


def _dense_check(m: Mechanism, path: ClosedChainPath, options: PlannerOptions, stats: PlanStats):
    """Evaluate the executed path densely; fill stats; list violations."""
    N = path.spline.n_intervals
    s = np.linspace(0.0, 1.0, N * options.dense_per_interval + 1)
    raw = path.spline(s)
    Q, residual = m.project(raw)
    knots = path.spline(path.spline.knots)
    stats.knot_residual = float(m.closure_norms(knots).max())
    stats.spline_residual = float(m.closure_norms(raw).max())
    stats.dense_residual = float(residual.max())
    stats.max_correction = float(np.abs(Q - raw).max())
    clear = min_clearance(m, Q)
    stats.min_clearance = float(clear.min())
    violations = [Violation(float(si), "collision", float(c)) for si, c in zip(s, clear) if c < 0]
    over = np.maximum(Q - m.upper, m.lower - Q).max(axis=1)
    violations += [Violation(float(si), "joint_limit", float(o)) for si, o in zip(s, over) if o > 1e-9]
    violations += [Violation(float(si), "closure", float(r)) for si, r in zip(s, residual) if r > 1e-9]
    return s, Q, violations
