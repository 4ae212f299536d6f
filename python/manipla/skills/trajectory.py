"""Joint references in time for a planned path, within each joint's velocity and acceleration.

Planners here time a piecewise-linear joint path as one synchronised
trapezoidal move per segment, stopping at each vertex, under a fraction of
each joint's limits (the Rubik planner: rubik.costs.CostModel), taking a
segment's time to be its slowest joint's. The executor moves every
joint of a segment along one normalised trapezoid s(τ) (so the arm follows
the straight line the planner checked for collisions) that keeps every
joint within both limits: peak speed 1/u and ramp time t_a = T − u with
u ≥ max_j Δq_j/v_j and u·t_a ≥ max_j Δq_j/a_j, the shortest such T being
2√A or V + A/V. For one joint that is the planner's time; for several whose
velocity-to-acceleration ratios differ it can be a little longer — no
shorter move along the line exists — and the run reports executed against
planned time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

STILL = 1e-200  # rad: a smaller move is none (its trapezoid overflows floats; it would last < 1e-99 s)


@dataclass(frozen=True)
class _Segment:
    start: float
    duration: float
    q0: np.ndarray
    dq: np.ndarray
    ramp: float  # s spent accelerating (and decelerating)

    def at(self, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q̇, q̈ at time tau into the segment."""
        s, sd, sdd = self._profile(tau)
        return self.q0 + s * self.dq, sd * self.dq, sdd * self.dq

    def sample(self, tau: float) -> tuple[list[float], list[float], list[float]]:
        """`at` as lists of floats (the same products and sums), for a loop that sends them on."""
        s, sd, sdd = self._profile(tau)
        dq = self.dq.tolist()
        return [q + s * d for q, d in zip(self.q0.tolist(), dq)], [sd * d for d in dq], [sdd * d for d in dq]

    def _profile(self, tau: float) -> tuple[float, float, float]:
        """s, ṡ, s̈ of the normalised trapezoid at time tau into the segment."""
        T, ta = self.duration, self.ramp
        tau = min(max(tau, 0.0), T)
        peak = 1.0 / (T - ta)  # normalised cruise speed: area under the trapezoid is 1
        accel = peak / ta
        if tau < ta:
            s, sd, sdd = 0.5 * accel * tau**2, accel * tau, accel
        elif tau <= T - ta:
            s, sd, sdd = 0.5 * accel * ta**2 + peak * (tau - ta), peak, 0.0
        else:
            left = T - tau
            s, sd, sdd = 1.0 - 0.5 * accel * left**2, accel * left, -accel
        return float(s), float(sd), float(sdd)


@dataclass(frozen=True)
class JointPath:
    """q(t) along waypoints (n × dof), stopping at each; `duration` equals the planner's path time."""

    segments: tuple[_Segment, ...]
    end: np.ndarray

    @classmethod
    def through(cls, waypoints, velocity, acceleration) -> JointPath:
        """Along `waypoints` (n × dof) at most `velocity` (rad/s) and `acceleration` (rad/s²) per joint."""
        points = np.atleast_2d(np.asarray(waypoints, float))
        v, a = np.asarray(velocity, float), np.asarray(acceleration, float)
        if not np.isfinite(points).all():
            raise ValueError("path: waypoints must be finite numbers")
        if v.shape != points.shape[1:] or a.shape != v.shape or not ((v > 0) & (a > 0)).all():
            raise ValueError(
                f"path: need a positive velocity and acceleration limit for each of {points.shape[1]} joints"
            )
        segments, clock = [], 0.0
        for q0, q1 in zip(points[:-1], points[1:]):
            dq = q1 - q0
            if not np.abs(dq).max() > STILL:
                continue
            cruise = float(np.max(np.abs(dq) / v))  # V: the time at full speed
            ramps = float(np.max(np.abs(dq) / a))  # A: what the accelerations need
            u = max(cruise, np.sqrt(ramps))
            duration = u + ramps / u
            segments.append(_Segment(clock, duration, q0, dq, duration - u))
            clock += duration
        return cls(tuple(segments), points[-1])

    @property
    def duration(self) -> float:
        return self.segments[-1].start + self.segments[-1].duration if self.segments else 0.0

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        for segment in self.segments:
            if t < segment.start + segment.duration:
                return segment.at(t - segment.start)
        zero = np.zeros_like(self.end)
        return self.end.copy(), zero, zero

    def sample(self, t: float) -> tuple[list[float], list[float], list[float]]:
        """`at` as lists of floats: what an ECP sends each period."""
        for segment in self.segments:
            if t < segment.start + segment.duration:
                return segment.sample(t - segment.start)
        zero = [0.0] * len(self.end)
        return self.end.tolist(), zero, list(zero)
