"""One-hand carries: the bound on the tool's angular acceleration, and the planner's refusal of a
cube whose layers would not follow."""

import copy

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from manipla.cube import Cube
from manipla.rubik.carry import angular_acceleration_bound, carry_verdict, unheld_inertia
from manipla.rubik.cell import LAYER_HOLD_TORQUE, SHIPPED, cell_from_dict
from manipla.rubik.costs import CostModel
from manipla.rubik.planner import plan_rubik

unit = st.floats(min_value=-1.0, max_value=1.0)


def _tool_angular_acceleration(robot, q, qd, qdd, h=1e-6) -> np.ndarray:
    """d/dt (J_ω(q) q̇), by a central difference along the motion: the truth the bound must cover."""

    def omega(t):
        return robot.kinematics().tool_jacobian(q + qd * t + qdd * t * t / 2)[3:] @ (qd + qdd * t)

    return (omega(h) - omega(-h)) / (2 * h)


@settings(max_examples=60, deadline=None)
@given(st.lists(unit, min_size=18, max_size=18))
def test_the_bound_covers_the_tools_angular_acceleration_at_any_state_within_the_limits(draw):
    cell = cell_from_dict(yaml.safe_load(SHIPPED.read_text()))
    robot, costs = cell.arms[0].robot, CostModel()
    v, a = robot.limits.velocity * costs.speed, robot.limits.acceleration * costs.acceleration
    x = np.array(draw)
    lo, hi = robot.limits.lower, robot.limits.upper
    q = lo + (x[:6] + 1) / 2 * (hi - lo)
    alpha = _tool_angular_acceleration(robot, q, x[6:12] * v, x[12:] * a)
    assert np.linalg.norm(alpha) <= angular_acceleration_bound(v, a) * (1 + 1e-6)


def test_the_bound_is_reached_by_one_joint_accelerating_alone():
    assert angular_acceleration_bound([0, 0, 0], [0, 2.0, 0]) == 2.0
    assert angular_acceleration_bound([1.0, 2.0, 3.0], [0, 0, 0]) == 1 * 2 + 1 * 3 + 2 * 3


def test_the_shipped_cell_carries_with_a_margin_and_says_so(cell):
    verdict = carry_verdict(cell)
    assert verdict.follows and verdict.hold == LAYER_HOLD_TORQUE
    assert verdict.demand == pytest.approx(unheld_inertia(0.057, 1) * verdict.acceleration)
    assert verdict.demand < verdict.hold / 5  # 0.0008 N·m against 0.0074


def test_a_cube_whose_layers_hold_too_little_gets_no_plan_and_the_reason():
    data = copy.deepcopy(yaml.safe_load(SHIPPED.read_text()))
    data["cube"]["layer_hold_torque_Nm"] = 1e-4
    plan = plan_rubik(Cube.from_moves("R"), cell_from_dict(data, SHIPPED.parent))
    assert plan.status == "infeasible" and "layer_hold_torque_Nm" in plan.reason
    assert plan.stats["carry"]["follows"] is False and plan.stats["carry"]["demand_Nm"] > 1e-4
