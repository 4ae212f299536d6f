"""Closure, projection and clearance of the mechanism vs the independent checker."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from manipla.chain import Arm, Box, Floor, Mechanism, PassiveJoint
from manipla.chain.checker import PathChecker
from manipla.chain.mechanism import SOFTMIN_SHARPNESS
from manipla.robots import RobotModel
from manipla.robots.transforms import pose, pose_error, rot_z, rpy_matrix


def test_reference_start_and_goal_close_the_chain(box_scene):
    problem, _, _ = box_scene
    m = problem.mechanism
    for q in (problem.q_start, problem.q_goal):
        assert np.linalg.norm(m.closure(q)) < 1e-14
        assert PathChecker(m).closure_residual(q) < 1e-14
    assert np.allclose(m.object_pose(problem.q_start)[:3, 3], [0.97, -0.40, 0.30], atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(1e-4, 3e-2))
def test_projection_closes_the_chain_near_the_manifold(box_scene, seed, size):
    problem, _, _ = box_scene
    m = problem.mechanism
    q = problem.q_start + np.random.default_rng(seed).normal(scale=size, size=m.nq)
    Q, residual = m.project(q[None, :])
    assert residual[0] < 1e-12
    assert PathChecker(m).closure_residual(Q[0]) < 1e-12
    assert np.abs(Q[0] - q).max() < 20 * size  # a nearby point, not a jump elsewhere


def test_closure_jacobian_matches_finite_differences(box_scene):
    m = box_scene[0].mechanism
    q = box_scene[0].q_start + 0.05
    _, J = m.closure_jac_fn(q)
    J = np.asarray(J)
    for j in range(m.nq):
        dq = np.zeros(m.nq)
        dq[j] = 1e-7
        assert np.allclose((m.closure(q + dq) - m.closure(q - dq)) / 2e-7, J[:, j], atol=1e-6)


def test_casadi_clearance_equals_coal_and_soft_minimum_is_conservative(box_scene):
    problem, _, _ = box_scene
    m = problem.mechanism
    checker = PathChecker(m)
    rng = np.random.default_rng(11)
    bound = np.log(m.n_spheres) / SOFTMIN_SHARPNESS
    for _ in range(30):
        q = rng.uniform(m.lower, m.upper)
        exact = float(np.asarray(m.clearances_fn(q)).min())
        assert exact == pytest.approx(checker.clearance(q), abs=1e-8)
        soft = np.asarray(m.soft_clearance_fn(q)).ravel().min()
        assert exact - bound - 1e-12 <= soft <= exact + 1e-12


def test_pose_error_is_zero_only_for_equal_poses():
    T = pose([1, 2, 3], rpy_matrix(0.3, -0.2, 1.0))
    assert np.abs(pose_error(T, T)).max() < 1e-15
    for angle in (1e-3, 1.0, 3.0):
        other = pose([1, 2, 3], T[:3, :3] @ rot_z(angle))
        assert np.linalg.norm(pose_error(T, other)) == pytest.approx(2 * np.tan(angle / 2))


def _hinged_mechanism():
    """Arm 1 holds a box, arm 2 a lid hinged to it about the object's y axis."""
    robot = RobotModel.shipped("irp6_6dof")
    down = np.diag([1.0, -1.0, -1.0])
    arms = [
        Arm(robot, pose([0, 0, 0]), pose([-0.3, 0, 0], down)),
        Arm(
            robot,
            pose([1.6, 0, 0], rot_z(np.pi)),
            pose([0.3, 0, 0.05], down),
            PassiveJoint("lid", np.array([0, 1.0, 0]), np.array([0.0, 0, 0.05]), -1.0, 1.0),
        ),
    ]
    return Mechanism(arms, [(np.zeros(3), 0.05)], [Box(np.array([0.8, 0, 0.1]), np.array([0.1] * 3)), Floor()])


def test_passive_joint_closure_agrees_with_the_checker():
    m = _hinged_mechanism()
    assert m.nq == 13
    checker = PathChecker(m)
    rng = np.random.default_rng(4)
    for _ in range(20):
        q = rng.uniform(m.lower, m.upper)
        assert np.linalg.norm(m.closure(q)) == pytest.approx(checker.closure_residual(q), rel=1e-9)
        Q, residual = m.project(q[None, :], max_iter=50)
        if residual[0] < 1e-12:  # far starts need not converge; the close ones must agree
            assert checker.closure_residual(Q[0]) < 1e-11


def test_a_mechanism_needs_two_arms():
    robot = RobotModel.shipped("irp6_5dof")
    with pytest.raises(ValueError, match="two arms"):
        Mechanism([Arm(robot, np.eye(4), np.eye(4))], [], [])


def test_batched_evaluators_and_numpy_clearance_equal_casadi(box_scene):
    """The planner's batched NumPy paths give what the CasADi functions give, point by point."""
    m = box_scene[0].mechanism
    Q = np.random.default_rng(5).uniform(m.lower, m.upper, (37, m.nq))
    exact = np.asarray(m.clearances_fn.map(Q.shape[0])(Q.T)).min(axis=0)
    assert np.abs(m.min_clearance(Q) - exact).max() < 1e-14
    H, J = m.batched(m.closure_jac_fn, Q.shape[0])(Q.T)
    H0, J0 = m.closure_jac_fn.map(Q.shape[0])(Q.T)
    assert np.array_equal(H, np.asarray(H0)) and np.array_equal(J, np.asarray(J0))
    assert np.array_equal(m.closure_norms(Q), np.linalg.norm(np.asarray(H0), axis=0))
    assert m.batched(m.closure_jac_fn, Q.shape[0]) is m.batched(m.closure_jac_fn, Q.shape[0])  # kept
