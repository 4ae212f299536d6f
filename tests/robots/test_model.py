"""Robot models: shipped arms, CasADi kinematics against Pinocchio, bad files."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from manipla.robots import RobotModel, RobotModelError
from manipla.robots.casadi_fk import points_function, tool_pose_function

# Standard DH rows [d, a, alpha] of the reference 5-DOF arm.
DH = [(0.70, 0, math.pi / 2), (0, 0.455, 0), (0, 0.67, 0), (0, 0, math.pi / 2), (0.25, 0, 0)]


def dh_tool_pose(q):
    T = np.eye(4)
    for (d, a, alpha), qi in zip(DH, q):
        c, s, ca, sa = np.cos(qi), np.sin(qi), np.cos(alpha), np.sin(alpha)
        T = T @ np.array([[c, -s * ca, s * sa, a * c], [s, c * ca, -c * sa, a * s], [0, sa, ca, d], [0, 0, 0, 1]])
    return T


@pytest.fixture(scope="module", params=["irp6_5dof", "irp6_6dof"])
def robot(request):
    return RobotModel.shipped(request.param)


def test_shipped_5dof_has_the_reference_limits():
    r = RobotModel.shipped("irp6_5dof")
    assert r.nq == 5
    assert np.allclose(np.degrees(r.limits.lower), [-160, 30, -150, -90, -170])
    assert np.allclose(np.degrees(r.limits.upper), [160, 150, -40, 110, 170])
    assert np.all(np.isfinite(r.limits.velocity)) and np.all(r.limits.acceleration > 0)
    assert {c.body for c in r.capsules} >= {"upper_arm", "forearm", "gripper"}


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=5, max_size=5))
def test_5dof_model_is_the_reference_dh_arm(q):
    r = RobotModel.shipped("irp6_5dof")
    assert np.abs(r.kinematics().tool_pose(np.array(q)) - dh_tool_pose(q)).max() < 1e-12


def test_casadi_tool_pose_equals_pinocchio(robot):
    f = tool_pose_function(robot)
    rng = np.random.default_rng(7)
    for _ in range(50):
        q = rng.uniform(robot.limits.lower, robot.limits.upper)
        R, p = f(q)
        T = robot.kinematics().tool_pose(q)
        assert np.abs(np.asarray(R) - T[:3, :3]).max() < 1e-12
        assert np.abs(np.asarray(p).ravel() - T[:3, 3]).max() < 1e-12


def test_casadi_body_points_equal_pinocchio(robot):
    points = [(c.body, c.b) for c in robot.capsules]
    f = points_function(robot, points)
    q = np.random.default_rng(3).uniform(robot.limits.lower, robot.limits.upper)
    poses = robot.kinematics().body_poses(q)
    expected = np.column_stack([poses[b][:3, :3] @ p + poses[b][:3, 3] for b, p in points])
    assert np.abs(np.asarray(f(q)) - expected).max() < 1e-12


def test_tool_jacobian_matches_finite_differences(robot):
    q = np.random.default_rng(5).uniform(robot.limits.lower, robot.limits.upper)
    J = robot.kinematics().tool_jacobian(q)
    eps = 1e-7
    for j in range(robot.nq):
        dq = np.zeros(robot.nq)
        dq[j] = eps
        dp = (robot.kinematics().tool_pose(q + dq)[:3, 3] - robot.kinematics().tool_pose(q - dq)[:3, 3]) / (2 * eps)
        assert np.abs(dp - J[:3, j]).max() < 1e-6


URDF = """<robot name="mixed">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="l1"/>
    <origin xyz="0.1 0 0.2" rpy="0.1 0.2 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="tilted" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.3 0" rpy="0 0 0"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="fixed_tool" type="fixed"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.2 0 0.1" rpy="0.5 0 0"/></joint>
  <joint name="rx" type="revolute"><parent link="l3"/><child link="tool"/>
    <origin xyz="0 0 0.1"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <link name="tool"/>
</robot>"""


def test_casadi_fk_handles_prismatic_unaligned_and_fixed_joints(tmp_path):
    path = tmp_path / "mixed.urdf"
    path.write_text(URDF)
    robot = RobotModel.from_file(path)
    kinds = {j.shortname() for j in robot.model.joints[1:]}
    assert "JointModelRevoluteUnaligned" in kinds and any("P" in k for k in kinds)
    f = tool_pose_function(robot)
    for q in np.random.default_rng(1).uniform(-0.5, 0.5, (20, robot.nq)):
        R, p = f(q)
        T = robot.kinematics().tool_pose(q)
        assert np.abs(np.asarray(R) - T[:3, :3]).max() < 1e-12
        assert np.abs(np.asarray(p).ravel() - T[:3, 3]).max() < 1e-12


def test_unknown_shipped_robot_names_the_known_ones():
    with pytest.raises(RobotModelError, match="irp6_5dof"):
        RobotModel.shipped("puma")


def test_missing_or_broken_files_are_rejected(tmp_path):
    with pytest.raises(RobotModelError, match="not found"):
        RobotModel.from_file(tmp_path / "nope.xml")
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body")
    with pytest.raises(RobotModelError, match="bad.xml"):
        RobotModel.from_file(bad)


def test_missing_tool_frame_is_rejected(tmp_path):
    path = tmp_path / "mixed.urdf"
    path.write_text(URDF)
    with pytest.raises(RobotModelError, match="gripper_tip"):
        RobotModel.from_file(path, tool_frame="gripper_tip")


def test_unsupported_joint_is_rejected(tmp_path):
    path = tmp_path / "ball.xml"
    path.write_text(
        '<mujoco><worldbody><body name="b"><joint type="ball"/><site name="tool"/></body></worldbody></mujoco>'
    )
    with pytest.raises(RobotModelError, match="not supported"):
        RobotModel.from_file(path)


def test_velocity_limit_with_wrong_count_is_rejected(tmp_path):
    path = tmp_path / "arm.xml"
    path.write_text(
        '<mujoco><custom><numeric name="velocity_limit" data="1 2"/></custom>'
        '<worldbody><body name="b"><joint type="hinge"/><site name="tool"/>'
        "</body></worldbody></mujoco>"
    )
    with pytest.raises(RobotModelError, match="velocity_limit has 2 values, expected 1"):
        RobotModel.from_file(path)


def test_no_configuration_puts_the_tool_beyond_the_reach_bound(robot):
    rng = np.random.default_rng(7)
    bound = robot.reach_bound
    reached = max(
        float(np.linalg.norm(robot.kinematics().tool_pose(rng.uniform(robot.limits.lower, robot.limits.upper))[:3, 3]))
        for _ in range(2000)
    )
    assert reached <= bound
    # the 5-DOF arm's DH chain laid straight: 0.70 + 0.455 + 0.67 + 0.25 m, the bound is that sum
    if robot.nq == 5:
        assert bound == pytest.approx(0.70 + 0.455 + 0.67 + 0.25, abs=1e-6)


def test_the_model_is_immutable_and_each_user_has_its_own_workspace():
    """Pinocchio's Model/Data split: the RobotModel is frozen (its limits read-only), and the scratch
    space of one user's kinematics is not another's."""
    import dataclasses
    import threading

    from manipla.robots import Workspaces

    robot = RobotModel.shipped("irp6_6dof")
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.name = "other"
    with pytest.raises(ValueError):
        robot.limits.lower[0] = 0.0
    rng = np.random.default_rng(3)
    q1, q2 = (rng.uniform(robot.limits.lower, robot.limits.upper) for _ in range(2))
    planner, checker = robot.kinematics(), robot.kinematics()
    planner.forward(q1)
    T1 = planner.frame(robot.tool_id).copy()
    checker.forward(q2)
    assert np.array_equal(planner.frame(robot.tool_id), T1)
    assert not np.allclose(checker.frame(robot.tool_id), T1)
    spaces = Workspaces()
    assert spaces.of(robot) is spaces.of(robot) and Workspaces().of(robot) is not spaces.of(robot)
    other: list = []
    thread = threading.Thread(target=lambda: other.append(spaces.of(robot)))
    thread.start()
    thread.join()
    assert other[0] is not spaces.of(robot)
