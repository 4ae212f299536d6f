"""The initial path: admissible point by point, then a least-squares fit.

Every point of the desired object path is reached by a damped Gauss–Newton
solve of closure plus weighted tracking (all points at once, vectorised),
then projected onto the closure manifold exactly. When the desired path
runs through an obstacle, the planner bends it: bump-shaped detours along
the world axes are tried, smallest first, and the first one whose points are
all collision-free is kept. The optimisation that follows tracks the
original desired path again, so the detour only chooses the way around.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .mechanism import Mechanism

DETOUR_DIRECTIONS = np.vstack([np.eye(3), -np.eye(3)])
DETOUR_AMPLITUDES = np.arange(0.05, 1.01, 0.05)


@dataclass
class InitialPath:
    s: np.ndarray
    Q: np.ndarray
    min_clearance: float
    max_tracking_error: float
    detour: tuple[np.ndarray, float] | None  # (direction, amplitude) if bent
    admissible: bool


def reach_poses(mech: Mechanism, targets: list[np.ndarray], Q0: np.ndarray, W: np.ndarray,
                iterations: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Configurations closest (in W) to each target object pose, closed exactly."""
    Q = np.array(Q0, dtype=float)
    m = Q.shape[0]
    Rd = np.hstack([T[:3, :3] for T in targets])
    pd = np.stack([T[:3, 3] for T in targets], axis=1)
    closure = mech.closure_jac_fn.map(m)
    tracking = mech.tracking_jac_fn.map(m)
    sqrtW = np.sqrt(W)
    damping = 1e-6
    for _ in range(iterations):
        H, Jh = closure(Q.T)
        E, Je = tracking(Q.T, Rd, pd)
        H = np.asarray(H).T
        E = np.asarray(E).T * sqrtW
        Jh = np.asarray(Jh).reshape(mech.n_closure, m, mech.nq).transpose(1, 0, 2)
        Je = np.asarray(Je).reshape(6, m, mech.nq).transpose(1, 0, 2) * sqrtW[None, :, None]
        r = np.concatenate([1e3 * H, E], axis=1)
        J = np.concatenate([1e3 * Jh, Je], axis=1)
        A = J.transpose(0, 2, 1) @ J + damping * np.eye(mech.nq)
        step = np.linalg.solve(A, (J.transpose(0, 2, 1) @ r[:, :, None]))[:, :, 0]
        Q = np.clip(Q - step, mech.lower, mech.upper)
        if np.abs(step).max() < 1e-10:
            break
    Q, _ = mech.project(Q)
    E, _ = tracking(Q.T, Rd, pd)
    return Q, np.linalg.norm(np.asarray(E).T * sqrtW, axis=1)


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
                 q_goal: np.ndarray, W: np.ndarray, margin: float, points: int = 51) -> InitialPath:
    s = np.linspace(0.0, 1.0, points)
    targets = [desired(si) for si in s]
    Q0 = (1 - s)[:, None] * q_start + s[:, None] * q_goal
    Q, err = _pin_ends(*reach_poses(mech, targets, Q0, W), q_start, q_goal)
    clear = min_clearance(mech, Q)
    if clear.min() >= margin:
        return InitialPath(s, Q, float(clear.min()), float(err.max()), None, True)
    best = InitialPath(s, Q, float(clear.min()), float(err.max()), None, False)
    shape = bump(s, clear < margin)
    for direction, amplitude in _detour_candidates(mech, targets, shape):
        bent = [_shifted(T, amplitude * k * direction) for T, k in zip(targets, shape)]
        Qb, errb = _pin_ends(*reach_poses(mech, bent, Q, W), q_start, q_goal)
        clear_b = min_clearance(mech, Qb)
        if clear_b.min() > best.min_clearance:
            best = InitialPath(s, Qb, float(clear_b.min()), float(errb.max()),
                               (direction, amplitude), False)
        if clear_b.min() >= margin and errb.max() < 1e-3:
            best.admissible = True
            return best
    return best


def _pin_ends(Q, err, q_start, q_goal):
    Q[0], Q[-1] = q_start, q_goal
    return Q, err


def _shifted(T: np.ndarray, offset: np.ndarray) -> np.ndarray:
    T = T.copy()
    T[:3, 3] += offset
    return T


def _detour_candidates(mech: Mechanism, targets, shape):
    """(direction, amplitude) pairs whose object alone clears, smallest first."""
    found = []
    moved = [(T, k) for T, k in zip(targets, shape) if k > 0]
    check = mech.object_clearance_fn.map(len(moved))
    R = np.hstack([T[:3, :3] for T, _ in moved])
    p = np.stack([T[:3, 3] for T, _ in moved], axis=1)
    k = np.array([k for _, k in moved])
    for direction in DETOUR_DIRECTIONS:
        for amplitude in DETOUR_AMPLITUDES:
            clear = np.asarray(check(R, p + amplitude * direction[:, None] * k[None, :])).min()
            if clear >= 0:
                found += [(direction, a) for a in DETOUR_AMPLITUDES if a >= amplitude][:4]
                break
    found.sort(key=lambda c: c[1])
    return found
