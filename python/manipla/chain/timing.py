"""Time scaling: the planned path under joint velocity and acceleration limits.

The seed's two-phase method for cooperating arms: an admissible path first,
then a time law s(t). All joints of all arms share one s(t), so the arms stay
synchronised and the chain stays closed. TOPP-RA computes the time-optimal
law on a dense, projected sampling of the path; positions are projected onto
the closure manifold again when sampled.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import toppra
import toppra.algorithm
import toppra.constraint

from .planner import ClosedChainPath

PASSIVE_LIMIT = 1e3  # passive joints are driven by the chain, not limited
SAFETY = 0.999  # TOPP-RA meets limits at its grid points; keep a hair below between them


class TimeLaw(Protocol):
    """TOPP-RA's trajectory: q(t) and its derivatives (order 1, 2) at the times t."""

    def __call__(self, t: np.ndarray, order: int = 0) -> np.ndarray: ...


@dataclass
class Trajectory:
    """q(t) for t ∈ [0, duration]: TOP-RA's law along the projected path."""

    path: ClosedChainPath
    toppra_trajectory: TimeLaw
    duration: float

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions (projected onto closure), velocities, accelerations at t."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration)
        traj = self.toppra_trajectory
        Q, _ = self.path.mechanism.project(traj(t))
        return Q, traj(t, 1), traj(t, 2)


def time_scale(path: ClosedChainPath, samples: int = 1001, speed_fraction: float = 1.0) -> Trajectory:
    """Time-optimal trajectory within speed_fraction of the joint limits."""
    m = path.mechanism
    s = np.linspace(0.0, 1.0, samples)
    Q = path(s)
    vmax = np.where(np.isfinite(m.velocity_limit), m.velocity_limit, PASSIVE_LIMIT) * speed_fraction * SAFETY
    amax = np.where(np.isfinite(m.acceleration_limit), m.acceleration_limit, PASSIVE_LIMIT) * speed_fraction * SAFETY
    geometric = toppra.SplineInterpolator(s, Q)
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.column_stack([-vmax, vmax])),
        toppra.constraint.JointAccelerationConstraint(np.column_stack([-amax, amax])),
    ]
    algorithm = toppra.algorithm.TOPPRA(
        constraints, geometric, parametrizer="ParametrizeConstAccel", gridpoints=np.linspace(0, 1, 401)
    )
    trajectory = algorithm.compute_trajectory(0.0, 0.0)
    if trajectory is None:
        raise RuntimeError("time scaling failed: TOPP-RA found no feasible time law")
    return Trajectory(path, trajectory, float(trajectory.duration))
