"""Inverse kinematics of one arm for many target poses at once.

Damped Gauss–Newton on the pose error (position difference and the smooth
rotation error of ``robots.transforms``), vectorised over targets × seeds
with one mapped CasADi function, so a whole reachability table (every cube
orientation × every grasp) is solved in one batch. Solutions are wrapped
into the joint limits where a 2π shift of a revolute joint allows it, then
deduplicated; every returned configuration meets the pose to ``tol``.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import lru_cache
from typing import Protocol

import casadi as ca
import numpy as np

from manipla.robots import RobotModel
from manipla.robots.casadi_fk import tool_pose_function

SEEDS = 12
ITERATIONS = 60
DAMPING = 1e-4
NEARLY = 0.05  # residual below which a missed target is worth a retry


class Seeds(Protocol):
    """Where the seed configurations come from: a numpy Generator, or a stand-in that gives
    chosen seeds (then no retry draws new ones)."""

    def uniform(self, low: np.ndarray, high: np.ndarray, size: tuple[int, int]) -> np.ndarray: ...


@lru_cache(maxsize=None)
def _step_function(robot: RobotModel) -> ca.Function:
    """(q, R_target, p_target) ↦ (error 6, Gauss–Newton step nq)."""
    fk = tool_pose_function(robot)
    q = ca.SX.sym("q", robot.nq)
    Rt = ca.SX.sym("Rt", 3, 3)
    pt = ca.SX.sym("pt", 3)
    R, p = fk(q)
    M = ca.mtimes(R.T, Rt)
    vee = ca.vertcat(M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1])
    rot = ca.mtimes(R, 2 * vee / (1 + ca.trace(M)))
    err = ca.vertcat(pt - p, rot)
    J = ca.jacobian(err, q)
    step = -ca.solve(ca.mtimes(J.T, J) + DAMPING * ca.SX.eye(robot.nq), ca.mtimes(J.T, err))
    return ca.Function("ik_step", [q, Rt, pt], [err, step])


def solve_ik(
    robot: RobotModel,
    targets: np.ndarray,
    seeds: int = SEEDS,
    tol: float = 1e-7,
    rng: np.random.Generator | Seeds | None = None,
    retries: int = 2,
) -> list[list[np.ndarray]]:
    """All distinct within-limit configurations found for each 4×4 target
    (given in the robot's base frame); an empty list means none was found
    (a target with none whose best seed came close — convergence is slow near
    the wrist singularity — is retried with four times the seeds and three
    times the iterations, `retries` times; one far out of reach is not)."""
    targets = np.asarray(targets, dtype=float).reshape(-1, 4, 4)
    rng = np.random.default_rng(0) if rng is None else rng
    found, closest = _solve(robot, targets, seeds, tol, rng, ITERATIONS)
    iterations = ITERATIONS
    for _ in range(retries if isinstance(rng, np.random.Generator) else 0):
        missing = [i for i, f in enumerate(found) if not f and closest[i] < NEARLY]
        if not missing:
            break
        seeds, iterations = seeds * 4, iterations * 3
        again, near = _solve(robot, targets[missing], seeds, tol, rng, iterations)
        for i, f, e in zip(missing, again, near):
            found[i], closest[i] = f, e
    return found


def _solve(robot, targets, seeds, tol, rng, iterations):
    """(solutions per target, smallest residual of any seed per target)."""
    lo, hi = robot.limits.lower, robot.limits.upper
    n = len(targets) * seeds
    Q = rng.uniform(lo, hi, size=(n, robot.nq))
    R_t = np.repeat(targets[:, :3, :3], seeds, axis=0)
    p_t = np.repeat(targets[:, :3, 3], seeds, axis=0)
    f = _step_function(robot).map(n)
    R_flat = np.hstack(list(R_t)) if n else np.zeros((3, 0))
    for _ in range(iterations):
        err, step = f(Q.T, R_flat, p_t.T)
        step = np.array(step).T
        scale = np.minimum(1.0, 0.5 / np.maximum(np.abs(step).max(axis=1, keepdims=True), 1e-12))
        Q = Q + scale * step
    err = np.linalg.norm(np.array(f(Q.T, R_flat, p_t.T)[0]).T, axis=1)
    ok = err < tol
    closest = err.reshape(len(targets), seeds).min(axis=1) if n else np.zeros(0)
    return [
        _distinct(
            [
                w
                for q in Q[i * seeds : (i + 1) * seeds][ok[i * seeds : (i + 1) * seeds]]
                for w in _within_limits(q, lo, hi)
            ]
        )
        for i in range(len(targets))
    ], list(closest)


def _within_limits(q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> list[np.ndarray]:
    """Every 2π-shift of q's joints that lies within [lo, hi] (a wrist with a
    range over 2π has two equivalent angles for each pose: both are kept)."""
    options = []
    for x, a, b in zip(q, lo, hi):
        first = x + 2 * np.pi * np.ceil((a - 1e-9 - x) / (2 * np.pi))
        options.append([v for v in np.arange(first, b + 1e-9, 2 * np.pi)] if np.isfinite(b - a) else [x])
        if not options[-1]:
            return []
    grids = np.meshgrid(*options, indexing="ij")
    return [np.array(v) for v in zip(*(g.ravel() for g in grids))]


def _distinct(Q: Iterable[np.ndarray], tol: float = 1e-4) -> list[np.ndarray]:
    kept: list[np.ndarray] = []
    for q in Q:
        if all(np.abs(q - k).max() > tol for k in kept):
            kept.append(q)
    return kept
