"""The initial path: admissible point by point, then a least-squares fit.

Every point of the desired object path is reached by a damped Gauss–Newton
solve of closure plus weighted tracking (all points at once, vectorised),
then projected onto the closure manifold exactly. A path of such points is
tried in a cascade, each stage only when the ones before it failed:

1. the desired path itself, reached from the joint interpolation of start
   and goal;
2. detours (`detours.py`): the desired path bent over its blocked stretch,
   along the world axes and a circle of directions perpendicular to it,
   smallest amplitude first; each bent path is reached from several seeds
   (`seeds()`: the straight-path solution, the joint interpolation, the
   last bent path of the same direction that reached its poses), because
   Gauss–Newton started far from the bent poses can stall at the joint
   limits. The first that closes, stays within the limits, reaches its
   poses and clears the obstacles by the margin is kept;
3. OMPL's projected-state-space BKPIECE1 (`sampling.py`): a collision-free
   path on the closure manifold, resampled by arc length.

Whichever stage gives it, the Ritz NLP then refines the path, tracking the
original desired path again, so a detour only chooses the way around.

When nothing is found, the status names the check that the best path
failed (closure, tracking, limits or clearance) and the reason gives the
figures of each: the straight path's, the best clearance of the detours
that did reach their poses, the best tracking error of those that did
clear, and the sampling planner's end.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Callable

import numpy as np

from ..core import Status
from .detours import DETOUR_AMPLITUDES, Detour, bump, detour_candidates
from .mechanism import Mechanism

TRACKING_TOLERANCE = 1e-3  # weighted pose error a detour's points must reach
CLOSURE_TOLERANCE = 1e-9  # ‖h(q)‖ of every point
LIMIT_TOLERANCE = 1e-9  # rad (or m) a projected point may lie outside the joint limits
MAX_STEP = 0.5  # rad per joint and Gauss–Newton iteration
SAMPLING_TIME = 5.0  # s of OMPL's constrained planner when no detour works


class Source(str, Enum):
    """Which stage of the cascade gave the initial path (or the best partial one)."""

    STRAIGHT = "straight"  # the desired path itself
    DETOUR = "detour"  # the desired path bent around the obstacles
    SAMPLED = "sampled"  # OMPL's constrained planner


class InitialStatus(Status):
    """Found, or the first check that the best path tried failed."""

    FOUND = "found"
    CLOSURE = "closure"  # some point does not close the chain (‖h‖ > CLOSURE_TOLERANCE)
    TRACKING = "tracking"  # some point misses its bent pose (weighted error ≥ TRACKING_TOLERANCE)
    LIMITS = "limits"  # some point lies outside the joint limits
    CLEARANCE = "clearance"  # some point comes closer to an obstacle than the margin

    @classmethod
    def successes(cls) -> frozenset[Status]:
        return frozenset({cls.FOUND})


@dataclass(frozen=True)
class Attempt:
    """One path of configurations and, per point, the figure of every check."""

    Q: np.ndarray  # points × nq, the ends exactly start and goal
    clearance: np.ndarray  # m, the smallest sphere clearance
    error: np.ndarray  # weighted pose error to the point's target (inf where the solve broke down)
    closure: np.ndarray  # ‖h(q)‖
    outside: np.ndarray  # how far outside the joint limits (0 inside)

    def status(self, margin: float, tracking: bool = True) -> InitialStatus:
        """The first failed check, in the order closure, tracking, limits, clearance."""
        if not self.closure.max() <= CLOSURE_TOLERANCE:
            return InitialStatus.CLOSURE
        if tracking and not self.error.max() < TRACKING_TOLERANCE:
            return InitialStatus.TRACKING
        if not self.outside.max() <= LIMIT_TOLERANCE:
            return InitialStatus.LIMITS
        if not self.clearance.min() >= margin:
            return InitialStatus.CLEARANCE
        return InitialStatus.FOUND

    def failing(self, margin: float) -> np.ndarray:
        """Points that fail closure, limits or clearance (where to bend the path)."""
        return (self.closure > CLOSURE_TOLERANCE) | (self.outside > LIMIT_TOLERANCE) | (self.clearance < margin)

    def rank(self, margin: float) -> tuple:
        """Larger is better among failures: closed, tracking, within limits, then clearance."""
        return (
            self.closure.max() <= CLOSURE_TOLERANCE,
            self.error.max() < TRACKING_TOLERANCE,
            self.outside.max() <= LIMIT_TOLERANCE,
            float(self.clearance.min()),
        )


@dataclass
class InitialPath:
    """Configurations at s, and how they came about: status, source, reason."""

    s: np.ndarray
    Q: np.ndarray
    status: InitialStatus
    source: Source
    min_clearance: float
    max_tracking_error: float  # NaN for a sampled path (it tracks nothing)
    detour: Detour | None = None  # the bend, if the path (or the best partial one) is a detour
    reason: str = ""  # why not found: the check that failed, with the figures of every stage
    tried: int = 0  # detour solves (candidates × seeds)

    @property
    def admissible(self) -> bool:
        return self.status is InitialStatus.FOUND

    @classmethod
    def of(
        cls, s, attempt: Attempt, status: InitialStatus, source: Source, detour: Detour | None = None, tried: int = 0
    ) -> InitialPath:
        return cls(
            s,
            attempt.Q,
            status,
            source,
            float(attempt.clearance.min()),
            float(attempt.error.max()),
            detour,
            tried=tried,
        )


@dataclass
class Tally:
    """The best figure of each check among the detours tried (for the reason)."""

    candidates: int = 0
    tried: int = 0
    tracked_clearance: float = -np.inf  # best clearance of the paths that reached their poses
    cleared_error: float = np.inf  # best tracking error of the paths that cleared
    outside: list[float] = field(default_factory=list)  # limit violations of paths that reached their poses

    def add(self, attempt: Attempt, margin: float) -> None:
        self.tried += 1
        closed = attempt.closure.max() <= CLOSURE_TOLERANCE
        tracks = closed and attempt.error.max() < TRACKING_TOLERANCE
        inside = attempt.outside.max() <= LIMIT_TOLERANCE
        if tracks and inside:
            self.tracked_clearance = max(self.tracked_clearance, float(attempt.clearance.min()))
        if tracks and not inside:
            self.outside.append(float(attempt.outside.max()))
        if closed and inside and attempt.clearance.min() >= margin:
            self.cleared_error = min(self.cleared_error, float(attempt.error.max()))


def reach_poses(
    mech: Mechanism, targets: list[np.ndarray], Q0: np.ndarray, W: np.ndarray, iterations: int = 40
) -> tuple[np.ndarray, np.ndarray]:
    """Configurations closest (in W) to each target object pose, closed exactly.

    Q0: m × nq starting configurations, one per target. Returns the m × nq
    configurations and each one's weighted pose error; a row whose iteration
    broke down (a target out of reach drives the rotation error to infinity
    at 180°) keeps its last finite configuration and reports an infinite
    error instead of raising.
    """
    Q = np.array(Q0, dtype=float)
    m = Q.shape[0]
    Rd = np.hstack([T[:3, :3] for T in targets])
    pd = np.stack([T[:3, 3] for T in targets], axis=1)
    closure = mech.batched(mech.closure_jac_fn, m)
    tracking = mech.batched(mech.tracking_jac_fn, m)
    sqrtW = np.sqrt(W)
    damping = 1e-6
    broken = np.zeros(m, dtype=bool)
    for _ in range(iterations):
        H, Jh = closure(Q.T)
        E, Je = tracking(Q.T, Rd, pd)
        H = H.T
        E = E.T * sqrtW
        Jh = Jh.reshape(mech.n_closure, m, mech.nq).transpose(1, 0, 2)
        Je = Je.reshape(6, m, mech.nq).transpose(1, 0, 2) * sqrtW[None, :, None]
        r = np.concatenate([1e3 * H, E], axis=1)
        J = np.concatenate([1e3 * Jh, Je], axis=1)
        broken |= ~(np.isfinite(r).all(axis=1) & np.isfinite(J).all(axis=(1, 2)))
        r[broken], J[broken] = 0.0, 0.0
        A = J.transpose(0, 2, 1) @ J + damping * np.eye(mech.nq)
        b = J.transpose(0, 2, 1) @ r[:, :, None]
        try:
            step = np.linalg.solve(A, b)[:, :, 0]
        except np.linalg.LinAlgError:  # numerically singular (near a 180° pose error)
            step = (np.linalg.pinv(A) @ b)[:, :, 0]
        broken |= ~np.isfinite(step).all(axis=1)
        step[broken] = 0.0
        # At most MAX_STEP rad per joint and iteration: far from the solution
        # Gauss–Newton overshoots into the clipped limits and stays there.
        step *= np.minimum(1.0, MAX_STEP / np.maximum(np.abs(step).max(axis=1, keepdims=True), 1e-300))
        Q = np.clip(Q - step, mech.lower, mech.upper)
        if np.abs(step).max() < 1e-10:
            break
    Q, residual = mech.project(Q)
    E, _ = tracking(Q.T, Rd, pd)
    err = np.linalg.norm(E.T * sqrtW, axis=1)
    err[broken | ~np.isfinite(err) | ~(residual < 1e-9)] = np.inf
    return Q, err


def min_clearance(mech: Mechanism, Q: np.ndarray) -> np.ndarray:
    """Smallest sphere clearance at each configuration (exact, not soft)."""
    return mech.min_clearance(Q)


def checked(mech: Mechanism, Q: np.ndarray, error: np.ndarray) -> Attempt:
    """Q (its ends already pinned) with the figures of every check."""
    closure = mech.closure_norms(Q)
    outside = np.maximum(np.maximum(Q - mech.upper, mech.lower - Q).max(axis=1), 0.0)
    return Attempt(Q, min_clearance(mech, Q), error, closure, outside)


def reach(
    mech: Mechanism, targets: list[np.ndarray], seed: np.ndarray, W: np.ndarray, q_start: np.ndarray, q_goal: np.ndarray
) -> Attempt:
    """The targets reached from seed (points × nq), the ends pinned to start and goal, checked."""
    Q, error = reach_poses(mech, targets, seed, W)
    Q[0], Q[-1] = q_start, q_goal
    return checked(mech, Q, error)


def seeds(straight: Attempt, interpolation: np.ndarray, last: Attempt | None) -> list[np.ndarray]:
    """Where to start reaching a bent path: the straight-path solution, the joint
    interpolation of start and goal, and the last bent path of the same direction."""
    return [straight.Q, interpolation] + ([last.Q] if last is not None else [])


def initial_path(
    mech: Mechanism,
    desired: Callable[[float], np.ndarray],
    q_start: np.ndarray,
    q_goal: np.ndarray,
    W: np.ndarray,
    margin: float,
    points: int = 51,
    sampling_time: float = SAMPLING_TIME,
) -> InitialPath:
    """Admissible configurations at `points` values of s, or the best found and why not.

    The cascade: the desired path itself, detours of it, and (for up to
    sampling_time s of OMPL; 0 turns it off) a sampling-based constrained
    planner. Returns an InitialPath whose status is FOUND, or names the
    check that the best partial path failed.
    """
    s = np.linspace(0.0, 1.0, points)
    targets = [desired(si) for si in s]
    interpolation = (1 - s)[:, None] * q_start + s[:, None] * q_goal
    straight = reach(mech, targets, interpolation, W, q_start, q_goal)
    status = straight.status(margin, tracking=False)  # the desired path needs no tracking to be usable
    if status is InitialStatus.FOUND:
        return InitialPath.of(s, straight, status, Source.STRAIGHT)
    found, best, tally = detour_search(mech, targets, s, straight, interpolation, W, margin)
    if found is not None:
        return found
    best.reason = _reason(best.status, straight, s, margin, tally)
    if sampling_time > 0:
        sampled, why = sampled_initial_path(mech, q_start, q_goal, margin, sampling_time, points)
        if sampled is not None:
            sampled.tried = tally.tried
            return sampled
        best.reason += f"; {why}"
    return best


def detour_search(mech: Mechanism, targets, s, straight: Attempt, interpolation, W, margin: float):
    """(the first admissible detour or None, the best partial path, the tally of every check)."""
    q_start, q_goal = straight.Q[0], straight.Q[-1]
    shape = bump(s, straight.failing(margin))
    candidates = detour_candidates(mech, targets, shape)
    tally = Tally(candidates=len(candidates))
    best = InitialPath.of(s, straight, straight.status(margin, tracking=False), Source.STRAIGHT)
    best_rank = straight.rank(margin)
    last: dict[int, Attempt] = {}  # direction index ↦ its last bent path that reached its poses
    for detour in candidates:
        bent = detour.poses(targets, shape)
        for seed in seeds(straight, interpolation, last.get(detour.index)):
            attempt = reach(mech, bent, seed, W, q_start, q_goal)
            tally.add(attempt, margin)
            status = attempt.status(margin)
            if status is InitialStatus.FOUND:
                return InitialPath.of(s, attempt, status, Source.DETOUR, detour, tally.tried), best, tally
            if attempt.rank(margin) > best_rank:
                best_rank = attempt.rank(margin)
                best = InitialPath.of(s, attempt, status, Source.DETOUR, detour)
            if status is InitialStatus.CLEARANCE:
                last[detour.index] = attempt
                break  # reached its poses but collides: another seed reaches the same poses
    best.tried = tally.tried
    return None, best, tally


def sampled_initial_path(mech: Mechanism, q_start, q_goal, margin: float, time_limit: float, points: int):
    """(InitialPath, "") from OMPL's projected BKPIECE1, resampled by arc length; else (None, why)."""
    from .sampling import sampled_path

    Q, status = sampled_path(mech, q_start, q_goal, margin, time_limit)
    if Q is None:
        return None, f"the sampling-based planner (OMPL BKPIECE1, {time_limit:g} s) found none: {status}"
    length = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Q, axis=0), axis=1))])
    t = np.linspace(0.0, 1.0, points) * length[-1]
    Q = np.column_stack([np.interp(t, length, Q[:, j]) for j in range(Q.shape[1])])
    Q, _ = mech.project(Q)  # OMPL's states are closed to 1e-4; these exactly
    Q[0], Q[-1] = q_start, q_goal
    attempt = checked(mech, Q, np.full(points, np.nan))
    status = attempt.status(0.0, tracking=False)  # between OMPL's states the margin may shrink
    if status is not InitialStatus.FOUND:
        return None, (
            f"the sampling-based planner's path, resampled, fails the {status.value} check "
            f"(clearance {attempt.clearance.min():.4f} m, closure {attempt.closure.max():.1e}, "
            f"outside the limits by {attempt.outside.max():.1e})"
        )
    return InitialPath.of(np.linspace(0.0, 1.0, points), attempt, status, Source.SAMPLED), ""


def _reason(status: InitialStatus, straight: Attempt, s: np.ndarray, margin: float, tally: Tally) -> str:
    """The check the best path failed, then the figures: the straight path's, the detours' best."""
    parts = [f"the {status.value} check failed: {_straight_reason(straight, s, margin)}"]
    if not tally.candidates:
        parts.append(f"no detour of up to {DETOUR_AMPLITUDES[-1]:g} m lets the object alone clear")
        return "; ".join(parts)
    detours = f"{tally.candidates} detours tried ({tally.tried} solves from several seeds): "
    if np.isfinite(tally.tracked_clearance):
        parts.append(
            detours + f"those that reach their poses collide (best clearance "
            f"{tally.tracked_clearance:.4f} m < margin {margin:g} m)"
        )
    elif tally.outside:
        parts.append(
            detours + f"those that reach their poses leave the joint limits (by {min(tally.outside):.1e} at best)"
        )
    else:
        parts.append(detours + f"none reaches its poses (tracking error < {TRACKING_TOLERANCE:g})")
    if np.isfinite(tally.cleared_error):
        parts.append(
            f"those that clear miss their poses (best tracking error "
            f"{tally.cleared_error:.2e} ≥ {TRACKING_TOLERANCE:g})"
        )
    return "; ".join(parts)


def _straight_reason(straight: Attempt, s: np.ndarray, margin: float) -> str:
    """What the straight path fails, with its figure and where."""
    bad = straight.failing(margin)
    where = f" on s ∈ [{s[bad].min():.2f}, {s[bad].max():.2f}]" if bad.any() else ""
    if not straight.closure.max() <= CLOSURE_TOLERANCE:
        return f"the straight path does not close (residual {straight.closure.max():.1e}){where}"
    if not straight.outside.max() <= LIMIT_TOLERANCE:
        return f"the straight path leaves the joint limits by {straight.outside.max():.1e}{where}"
    return f"the straight path has clearance {straight.clearance.min():.4f} m < margin {margin:g} m{where}"
