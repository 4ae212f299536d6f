"""Path quality figures, defined as in the closed-chain reference.

Every method's path is evaluated as it would be executed, sampled at 1000
points (by parameter for splines, by arc length for polylines):
length (C-space, rad), S2 = Σ‖Δ²q‖² and acc proxy = max|Δ²q|·199² after
uniform arc-length resampling to 200 points, the dense closure residual and
clearance, and the tracking cost J with s = normalised arc length.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..robots.transforms import pose_error
from .checker import PathChecker


def arc_length_parameter(Q: np.ndarray) -> np.ndarray:
    """Normalised cumulative C-space arc length of a sampled path."""
    steps = np.linalg.norm(np.diff(Q, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(steps)])
    return s / s[-1] if s[-1] > 0 else np.linspace(0, 1, len(Q))


def resample(Q: np.ndarray, count: int) -> np.ndarray:
    """count points uniformly spaced in arc length along a polyline."""
    s = arc_length_parameter(Q)
    t = np.linspace(0.0, 1.0, count)
    return np.column_stack([np.interp(t, s, Q[:, j]) for j in range(Q.shape[1])])


def path_metrics(checker: PathChecker, Q: np.ndarray, desired: Callable[[float], np.ndarray], W: np.ndarray) -> dict:
    """The reference metrics of a path given as ~1000 executed samples Q."""
    Q = np.asarray(Q, dtype=float)
    Q200 = resample(Q, 200)
    d2 = np.diff(Q200, n=2, axis=0)
    s = arc_length_parameter(Q)
    errors = []
    for si, q in zip(s, Q):
        e = pose_error(desired(si), checker.object_poses(q)[0])
        errors.append(float(e @ (W * e)))
    return {
        "length": float(np.linalg.norm(np.diff(Q, axis=0), axis=1).sum()),
        "S2": float((d2**2).sum()),
        "acc_proxy": float(np.abs(d2).max() * 199**2),
        "dense_residual": max(checker.closure_residual(q) for q in Q),
        "dense_clearance": min(checker.clearance(q) for q in Q) if checker.m.obstacles else np.inf,
        "tracking_J": float(np.trapezoid(errors, s)),
    }
