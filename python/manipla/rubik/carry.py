"""Whether a one-hand carry takes the whole cube along, or leaves layers behind.

An arm carrying the cube alone (the pick-up from the stand, an in-hand
reorientation, the put-down) grips one or two layers; the others follow
only through the cube's mechanism. About any axis but the gripped face's,
the mechanism carries them rigidly: a layer across that axis includes
gripped cubies. About the gripped face's axis the unheld layers are free
to turn, and only the cube's friction and detent (the cell's
`layer_hold_torque`) make them follow the wrist's angular acceleration.

The demand is the unheld layers' moment of inertia about that axis times
the largest angular acceleration the carrying tool can have. That bound
needs no path: for revolute joints the tool's angular velocity is
Σ z_i q̇_i, so its derivative is at most Σ |q̈_i| + Σ_{j<i} |q̇_j| |q̇_i|
(each axis z_i turns with the joints before it), at the joint speed and
acceleration limits the plans are timed with. The planner carries only
where the demand is below the hold torque; otherwise no carry is safe and
the cell cannot handle that cube. The gravity on the unheld layers has no
moment about the axis (their centre of mass is on it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cell import Cell
from .costs import CostModel

CUBE_MASS = 0.09  # kg, a speed cube (sim.puzzle_cube's MASS)


@dataclass(frozen=True)
class CarryVerdict:
    follows: bool
    demand: float  # N·m the unheld layers need to follow the fastest carry
    hold: float  # N·m the cube's layers resist with (the cell's layer_hold_torque)
    acceleration: float  # rad/s², the bound on the carrying tool's angular acceleration

    @property
    def reason(self) -> str:
        return (
            f"a one-hand carry could leave the cube's unheld layers behind: following the wrist's "
            f"angular acceleration (up to {self.acceleration:.1f} rad/s²) takes {self.demand:.2g} N·m about "
            f"the gripped face's axis, more than the {self.hold:.2g} N·m its layers hold with "
            f"(cube/layer_hold_torque_Nm)"
        )

    def to_dict(self) -> dict:
        return {
            "follows": self.follows,
            "demand_Nm": self.demand,
            "hold_Nm": self.hold,
            "acceleration_rad_s2": self.acceleration,
        }


def unheld_inertia(size: float, layers_held: int, mass: float = CUBE_MASS) -> float:
    """kg·m² of the layers not gripped about the gripped face's axis: (3 − held) thirds of the cube,
    each a square slab of side `size` (m·s²/6)."""
    return mass * (3 - layers_held) / 3 * size**2 / 6


def angular_acceleration_bound(velocity: np.ndarray, acceleration: np.ndarray) -> float:
    """rad/s²: the most a serial arm's last link can accelerate in rotation at these joint speeds
    (rad/s) and accelerations (rad/s²)."""
    v, a = np.abs(np.asarray(velocity, float)), np.abs(np.asarray(acceleration, float))
    return float(a.sum() + (v.sum() ** 2 - (v**2).sum()) / 2)


def carry_verdict(cell: Cell, costs: CostModel = CostModel()) -> CarryVerdict:
    """Whether every one-hand carry the planner may make keeps the cube in one piece (the worst
    case: one layer gripped, by the arm that can accelerate the most)."""
    bound = max(
        angular_acceleration_bound(
            arm.robot.limits.velocity * costs.speed, arm.robot.limits.acceleration * costs.acceleration
        )
        for arm in cell.arms
    )
    demand = unheld_inertia(cell.cube_size, 1) * bound
    return CarryVerdict(demand <= cell.layer_hold_torque, demand, cell.layer_hold_torque, bound)
