"""Uniform cubic B-splines on [0, 1] (the seed's eq. 13–16).

N equal intervals, N + 3 control points per coordinate. On interval i with
local parameter t = sN − i the four non-zero basis functions are the
normalised cubic B-splines; each is C² and non-zero on four intervals only
(local modification), and they sum to one (partition of unity), so the
curve stays in the convex hull of its control points.
"""

from __future__ import annotations

import numpy as np


def _local(t: np.ndarray, derivative: int) -> np.ndarray:
    """The four basis values (or derivatives in t) at local parameters t."""
    if derivative == 0:
        return np.stack([(1 - t) ** 3, 3 * t**3 - 6 * t**2 + 4, -3 * t**3 + 3 * t**2 + 3 * t + 1, t**3], axis=-1) / 6.0
    if derivative == 1:
        return np.stack([-3 * (1 - t) ** 2, 9 * t**2 - 12 * t, -9 * t**2 + 6 * t + 3, 3 * t**2], axis=-1) / 6.0
    if derivative == 2:
        return np.stack([6 * (1 - t), 18 * t - 12, -18 * t + 6, 6 * t], axis=-1) / 6.0
    if derivative == 3:
        return np.broadcast_to(np.array([-1.0, 3.0, -3.0, 1.0]), t.shape + (4,)).copy()
    raise ValueError(f"derivative must be 0..3, got {derivative}")


def interval_of(s: np.ndarray, n_intervals: int) -> tuple[np.ndarray, np.ndarray]:
    """(interval index, local parameter in [0, 1]) of every s in [0, 1]."""
    s = np.asarray(s, dtype=float)
    if np.any(s < 0) or np.any(s > 1):
        raise ValueError("spline parameter s must lie in [0, 1]")
    i = np.minimum(np.floor(s * n_intervals).astype(int), n_intervals - 1)
    return i, s * n_intervals - i


def basis_matrix(s: np.ndarray, n_intervals: int, derivative: int = 0) -> np.ndarray:
    """Matrix B (len(s) × (N+3)) with q(s) = B @ C for control points C."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    i, t = interval_of(s, n_intervals)
    B = np.zeros((s.size, n_intervals + 3))
    rows = np.arange(s.size)[:, None]
    B[rows, i[:, None] + np.arange(4)] = _local(t, derivative) * float(n_intervals) ** derivative
    return B


def fit(s: np.ndarray, values: np.ndarray, n_intervals: int, q_start=None, q_end=None) -> np.ndarray:
    """Least-squares control points through samples, ends met exactly."""
    B = basis_matrix(s, n_intervals)
    if q_start is None:
        return np.linalg.lstsq(B, values, rcond=None)[0]
    ends = basis_matrix(np.array([0.0, 1.0]), n_intervals)
    rhs_ends = np.vstack([q_start, q_end])
    n = n_intervals + 3
    # KKT system of min ‖B C − V‖² s.t. ends C = rhs_ends.
    K = np.block([[B.T @ B, ends.T], [ends, np.zeros((2, 2))]])
    rhs = np.vstack([B.T @ values, rhs_ends])
    return np.linalg.solve(K, rhs)[:n]


class CubicBSpline:
    """q(s) for s ∈ [0, 1] from an (N+3) × n array of control points."""

    def __init__(self, control_points: np.ndarray):
        self.control_points = np.asarray(control_points, dtype=float)
        if self.control_points.ndim != 2 or self.control_points.shape[0] < 4:
            raise ValueError("control points must be an (N+3) × n array with N ≥ 1")
        self.n_intervals = self.control_points.shape[0] - 3

    def __call__(self, s, derivative: int = 0) -> np.ndarray:
        return basis_matrix(s, self.n_intervals, derivative) @ self.control_points

    @property
    def knots(self) -> np.ndarray:
        return np.linspace(0.0, 1.0, self.n_intervals + 1)
