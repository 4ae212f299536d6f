import coal
import numpy as np
from hypothesis import given, settings, strategies as st

from manipla.robots import RobotModel
from manipla.robots.transforms import pose
from manipla.rubik.collision import arm_capsules, arm_capsules_batch, segment_box_distances, segment_distances
from manipla.rubik.ik import solve_ik

points = st.lists(st.floats(-1, 1, allow_nan=False), min_size=12, max_size=12)


def _coal_capsule(a, b, r):
    z = (b - a) / np.linalg.norm(b - a)
    x = np.cross(z, [1.0, 0, 0] if abs(z[0]) < 0.9 else [0, 1.0, 0])
    x /= np.linalg.norm(x)
    tf = coal.Transform3s()
    tf.setRotation(np.column_stack([x, np.cross(z, x), z]))
    tf.setTranslation((a + b) / 2)
    return coal.Capsule(r, float(np.linalg.norm(b - a))), tf


@given(points)
def test_segment_distance_matches_coal(v):
    p0, p1, q0, q1 = (np.array(v[i : i + 3]) for i in range(0, 12, 3))
    if min(np.linalg.norm(p1 - p0), np.linalg.norm(q1 - q0)) < 1e-3:
        return
    mine = segment_distances(p0[None], p1[None], q0[None], q1[None])[0] - 0.02
    ca, ta = _coal_capsule(p0, p1, 0.01)
    cb, tb = _coal_capsule(q0, q1, 0.01)
    ref = coal.distance(ca, ta, cb, tb, coal.DistanceRequest(), coal.DistanceResult())
    if ref > 1e-6:
        assert abs(mine - ref) < 1e-6


@given(points)
def test_segment_box_distance_is_exact(v):
    p0, p1 = np.array(v[:3]), np.array(v[3:6])
    centre, half = np.array(v[6:9]) * 0.3, np.abs(np.array(v[9:12])) * 0.3 + 0.01
    t = np.linspace(0, 1, 20001)[:, None]
    gap = np.maximum(np.abs(p0 + t * (p1 - p0) - centre) - half, 0)
    brute = np.sqrt((gap * gap).sum(axis=1)).min()
    assert abs(segment_box_distances(p0[None], p1[None], centre, half)[0] - brute) < 1e-4


def test_batched_capsules_equal_the_single_ones(cell):
    arm = cell.arms[1]
    Q = np.random.default_rng(0).uniform(arm.robot.limits.lower, arm.robot.limits.upper, (5, 6))
    A, B, r, grip = arm_capsules_batch(cell, arm, Q)
    for i, q in enumerate(Q):
        one = arm_capsules(cell, arm, q)
        assert np.allclose(A[i], one.a) and np.allclose(B[i], one.b)
        assert np.array_equal(grip, one.finger) and np.allclose(r, one.radius)


@settings(max_examples=10, derandomize=True)
@given(st.integers(0, 10_000))
def test_ik_reaches_poses_of_random_configurations_within_limits(seed):
    """Away from the wrist singularity (wrist yaw ±90°, where Gauss–Newton
    converges slowly and a pose can be missed)."""
    robot = RobotModel.shipped("irp6_6dof")
    q = np.random.default_rng(seed).uniform(robot.limits.lower, robot.limits.upper)
    q[4] = np.clip(q[4], -np.radians(75), np.radians(75))
    target = robot.kinematics().tool_pose(q)
    found = solve_ik(robot, target[None])[0]
    assert found, "a pose of a configuration within the limits must be reachable"
    for sol in found:
        assert robot.within_limits(sol)
        assert np.abs(robot.kinematics().tool_pose(sol) - target).max() < 1e-6


def test_ik_reports_an_unreachable_pose_as_empty():
    robot = RobotModel.shipped("irp6_6dof")
    assert solve_ik(robot, pose([5.0, 0, 0])[None]) == [[]]
