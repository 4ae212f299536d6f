"""The initial path: admissible point by point, then a least-squares fit.

Every point of the desired object path is reached by a damped Gauss–Newton
solve of closure plus weighted tracking (all points at once, vectorised),
then projected onto the closure manifold exactly. When the desired path
runs through an obstacle, the planner bends it with a smooth bump over the
blocked stretch. The bump's direction is tried among the world axes and
the directions perpendicular to the straight path (a circle of them), each
with the smallest amplitudes at which the object alone clears, smallest
first and, among equal ones, the direction with more free space first. A
bent path is reached from several seeds (the straight-path solution, the
joint interpolation of start and goal, the last bent path in the same
direction), because Gauss–Newton started far from the bent poses can stall
at the joint limits. The first detour that is collision-free with the
margin and tracks its poses is kept. The optimisation that follows tracks
the original desired path again, so the detour only chooses the way around.

When no detour works, OMPL's projected-state-space BKPIECE1 plans a
collision-free path on the closure manifold (`sampling.py`), resampled
by arc length: a feasible problem then still gets an initial path, which
the Ritz NLP refines like any other.

When nothing is found, the reason names the check that failed, with the
best figures reached: the clearance of the paths that did track their
poses, and the tracking error of the paths that did clear.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .mechanism import Mechanism

AXES = np.vstack([np.eye(3), -np.eye(3)])
CIRCLE = 12  # directions perpendicular to the straight path, 30° apart
DETOUR_AMPLITUDES = np.arange(0.05, 1.01, 0.05)
AMPLITUDES_PER_DIRECTION = 4  # from the smallest at which the object alone clears
TRACKING_TOLERANCE = 1e-3  # weighted pose error a detour's points must reach
MAX_STEP = 0.5  # rad per joint and Gauss–Newton iteration
SAMPLING_TIME = 5.0  # s of OMPL's constrained planner when no detour works


@dataclass
class InitialPath:
    s: np.ndarray
    Q: np.ndarray
    min_clearance: float
    max_tracking_error: float
    detour: tuple[np.ndarray, float] | None  # (direction, amplitude) if bent
    admissible: bool
    reason: str = ""  # why not admissible: the check that failed, with figures
    tried: int = 0  # detours reached (candidates × seeds)
    source: str = "straight"  # "straight", "detour" or "sampled" (OMPL, when no detour worked)


def reach_poses(mech: Mechanism, targets: list[np.ndarray], Q0: np.ndarray, W: np.ndarray,
                iterations: int = 40) -> tuple[np.ndarray, np.ndarray]:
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
    closure = mech.closure_jac_fn.map(m)
    tracking = mech.tracking_jac_fn.map(m)
    sqrtW = np.sqrt(W)
    damping = 1e-6
    broken = np.zeros(m, dtype=bool)
    for _ in range(iterations):
        H, Jh = closure(Q.T)
        E, Je = tracking(Q.T, Rd, pd)
        H = np.asarray(H).T
        E = np.asarray(E).T * sqrtW
        Jh = np.asarray(Jh).reshape(mech.n_closure, m, mech.nq).transpose(1, 0, 2)
        Je = np.asarray(Je).reshape(6, m, mech.nq).transpose(1, 0, 2) * sqrtW[None, :, None]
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
    err = np.linalg.norm(np.asarray(E).T * sqrtW, axis=1)
    err[broken | ~np.isfinite(err) | ~(residual < 1e-9)] = np.inf
    return Q, err


def min_clearance(mech: Mechanism, Q: np.ndarray) -> np.ndarray:
    """Smallest sphere clearance at each configuration (exact, not soft)."""
    if not mech.obstacles:
        return np.full(Q.shape[0], np.inf)
    return np.asarray(mech.clearances_fn.map(Q.shape[0])(Q.T)).min(axis=0)


def bump(s: np.ndarray, blocked: np.ndarray) -> np.ndarray:
    """1 over the blocked stretch, smooth ramps to 0 before and after it."""
    a, b = s[blocked].min(), s[blocked].max()
    width = max(1e-3, min(0.2, a, 1 - b))
    rise = np.clip((s - (a - width)) / width, 0, 1)
    fall = np.clip(((b + width) - s) / width, 0, 1)
    ramp = np.minimum(rise, fall)
    return ramp * ramp * (3 - 2 * ramp)


def initial_path(mech: Mechanism, desired: Callable[[float], np.ndarray], q_start: np.ndarray,
                 q_goal: np.ndarray, W: np.ndarray, margin: float, points: int = 51,
                 sampling_time: float = SAMPLING_TIME) -> InitialPath:
    """Admissible configurations at `points` values of s, or the best found and why not.

    Tried in turn: the desired path itself, bent detours of it, and (for
    up to sampling_time s of OMPL; 0 turns it off) a sampling-based
    constrained planner.
    """
    s = np.linspace(0.0, 1.0, points)
    targets = [desired(si) for si in s]
    Q0 = (1 - s)[:, None] * q_start + s[:, None] * q_goal
    Q, err = _pin_ends(*reach_poses(mech, targets, Q0, W), q_start, q_goal)
    clear = min_clearance(mech, Q)
    if clear.min() >= margin:
        return InitialPath(s, Q, float(clear.min()), float(err.max()), None, True)
    blocked = clear < margin
    straight = (f"the straight path has clearance {clear.min():.4f} m < margin {margin:g} m "
                f"on s ∈ [{s[blocked].min():.2f}, {s[blocked].max():.2f}]")
    best = InitialPath(s, Q, float(clear.min()), float(err.max()), None, False)
    best_score = (bool(err.max() < TRACKING_TOLERANCE), best.min_clearance)
    shape = bump(s, blocked)
    candidates = detour_candidates(mech, targets, shape)
    tracked_clear, cleared_err, tried = -np.inf, np.inf, 0  # best of each check among the others
    last: dict[int, np.ndarray] = {}  # direction index ↦ its last bent path that tracked
    for index, direction, amplitude in candidates:
        bent = [_shifted(T, amplitude * k * direction) for T, k in zip(targets, shape)]
        seeds = [Q, Q0] + ([last[index]] if index in last else [])
        for seed in seeds:
            tried += 1
            Qb, errb = _pin_ends(*reach_poses(mech, bent, seed, W), q_start, q_goal)
            clear_b = min_clearance(mech, Qb)
            c, e = float(clear_b.min()), float(errb.max())
            tracks, clears = e < TRACKING_TOLERANCE, c >= margin
            if tracks:
                last[index] = Qb
                tracked_clear = max(tracked_clear, c)
            if clears:
                cleared_err = min(cleared_err, e)
            if tracks and clears:
                return InitialPath(s, Qb, c, e, (direction, amplitude), True, tried=tried, source="detour")
            if (tracks, c) > best_score:  # the best failure: tracking, then the most clearance
                best, best_score = InitialPath(s, Qb, c, e, (direction, amplitude), False), (tracks, c)
            if tracks:
                break  # tracked but collides: another seed reaches the same poses
    best.tried = tried
    best.reason = _reason(straight, len(candidates), tried, tracked_clear, cleared_err, margin)
    if sampling_time > 0:
        sampled, why = sampled_initial_path(mech, q_start, q_goal, margin, sampling_time, points)
        if sampled is not None:
            sampled.tried = tried
            return sampled
        best.reason += f"; {why}"
    return best


def sampled_initial_path(mech: Mechanism, q_start, q_goal, margin: float, time_limit: float, points: int):
    """(InitialPath, "") from OMPL's projected BKPIECE1, resampled by arc length; else (None, why)."""
    from .sampling import sampled_path

    Q, status = sampled_path(mech, q_start, q_goal, margin, time_limit)
    if Q is None:
        return None, f"the sampling-based planner (OMPL BKPIECE1, {time_limit:g} s) found none: {status}"
    length = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Q, axis=0), axis=1))])
    t = np.linspace(0.0, 1.0, points) * length[-1]
    Q = np.column_stack([np.interp(t, length, Q[:, j]) for j in range(Q.shape[1])])
    Q, residual = mech.project(Q)  # OMPL's states are closed to 1e-4; these exactly
    Q[0], Q[-1] = q_start, q_goal
    clear = min_clearance(mech, Q)
    if not (residual.max() < 1e-9 and clear.min() >= 0 and np.all(Q >= mech.lower) and np.all(Q <= mech.upper)):
        return None, (f"the sampling-based planner's path, resampled, is not admissible "
                      f"(clearance {clear.min():.4f} m, closure {residual.max():.1e})")
    s = np.linspace(0.0, 1.0, points)
    return InitialPath(s, Q, float(clear.min()), float("nan"), None, True, source="sampled"), ""


def _reason(straight: str, candidates: int, tried: int, tracked_clear: float, cleared_err: float,
            margin: float) -> str:
    if not candidates:
        return f"{straight}, and no detour of up to {DETOUR_AMPLITUDES[-1]:g} m lets the object alone clear"
    parts = [f"{straight}; {candidates} detours ({tried} solves from several seeds) tried"]
    if np.isfinite(tracked_clear):
        parts.append(f"those that reach their poses collide (best clearance {tracked_clear:.4f} m "
                     f"< margin {margin:g} m)")
    else:
        parts.append("none reaches its poses")
    if np.isfinite(cleared_err):
        parts.append(f"those that clear miss their poses (best tracking error {cleared_err:.2e} "
                     f"> {TRACKING_TOLERANCE:g})")
    return "; ".join(parts)


def _pin_ends(Q, err, q_start, q_goal):
    Q[0], Q[-1] = q_start, q_goal
    return Q, err


def _shifted(T: np.ndarray, offset: np.ndarray) -> np.ndarray:
    T = T.copy()
    T[:3, 3] += offset
    return T


def detour_directions(chord: np.ndarray) -> np.ndarray:
    """Unit directions to bend along: the world axes and a circle perpendicular to chord."""
    directions = list(AXES)
    n = np.linalg.norm(chord)
    if n > 1e-9:
        t = chord / n
        u = np.cross(t, [0.0, 0.0, 1.0])
        if np.linalg.norm(u) < 1e-6:  # a vertical path: any horizontal u
            u = np.cross(t, [1.0, 0.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(t, u)
        for angle in 2 * np.pi * np.arange(CIRCLE) / CIRCLE:
            d = np.cos(angle) * u + np.sin(angle) * v
            if all(d @ e < 0.999 for e in directions):  # not a repeat of an axis
                directions.append(d)
    return np.array(directions)


def detour_candidates(mech: Mechanism, targets, shape) -> list[tuple[int, np.ndarray, float]]:
    """(direction index, direction, amplitude) whose object alone clears.

    Per direction, the AMPLITUDES_PER_DIRECTION smallest amplitudes at which
    the object alone clears every obstacle; all sorted by amplitude, then by
    the object's clearance there (more free space first).
    """
    found = []
    moved = [(T, k) for T, k in zip(targets, shape) if k > 0]
    check = mech.object_clearance_fn.map(len(moved))
    R = np.hstack([T[:3, :3] for T, _ in moved])
    p = np.stack([T[:3, 3] for T, _ in moved], axis=1)
    k = np.array([k for _, k in moved])
    chord = targets[-1][:3, 3] - targets[0][:3, 3]
    for index, direction in enumerate(detour_directions(chord)):
        for amplitude in DETOUR_AMPLITUDES:
            clear = np.asarray(check(R, p + amplitude * direction[:, None] * k[None, :])).min()
            if clear >= 0:
                found += [(amplitude, -clear, index, direction, a)
                          for a in DETOUR_AMPLITUDES if a >= amplitude][:AMPLITUDES_PER_DIRECTION]
                break
    found.sort(key=lambda c: (round(c[4], 9), c[1], c[2]))
    return [(index, direction, a) for _, _, index, direction, a in found]
