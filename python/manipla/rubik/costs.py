"""How long each skill takes: the execution-time model the planner minimises.

Joint motions are timed as synchronised trapezoidal profiles under a fraction
of each joint's velocity and acceleration limits (the time of the slowest
joint); a layer turn is the wrist-roll motion plus a settling phase under
position–force control; grasping, releasing and localising are constants.
The same model times the realised paths, so estimated and planned times are
comparable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CostModel:
    speed: float = 0.5  # fraction of the joint velocity limits
    acceleration: float = 0.5  # fraction of the joint acceleration limits
    grasp_s: float = 0.4  # closing the jaws under force control
    release_s: float = 0.3
    turn_settle_s: float = 0.3  # force-controlled settling at the end of a turn
    localize_s: float = 1.0  # image capture and pose estimate

    def __post_init__(self):
        for name in ("speed", "acceleration"):
            if not 0 < getattr(self, name) <= 1:
                raise ValueError(f"{name} must be in (0, 1], got {getattr(self, name)}")
        for name in ("grasp_s", "release_s", "turn_settle_s", "localize_s"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be ≥ 0, got {getattr(self, name)}")

    def move_time(self, dq: np.ndarray, v_max: np.ndarray, a_max: np.ndarray) -> np.ndarray:
        """Time of a synchronised joint move (rows of dq: one move each)."""
        dq = np.abs(np.atleast_2d(dq))
        v = v_max * self.speed
        a = a_max * self.acceleration
        full = dq >= v * v / a
        t = np.where(full, dq / v + v / a, 2 * np.sqrt(dq / a))
        return t.max(axis=1)

    def path_time(self, Q: np.ndarray, v_max: np.ndarray, a_max: np.ndarray) -> float:
        """Time of a piecewise-linear joint path, stopping at each vertex."""
        if len(Q) < 2:
            return 0.0
        return float(self.move_time(np.diff(Q, axis=0), v_max, a_max).sum())
