"""The per-period code paths written on floats give numpy's results to the last bit.

The wrist sensor, the joint servo's terms and the task-frame law run every
physics step, so they are written on Python floats; a run must not change
by one rounding for it. Each is checked here against the plain numpy
formula it stands for, written out again.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from manipla.sim import FORCE, POSITION, Box, HybridGains, TaskFrameCommand
from manipla.sim.edp import _pinv_symmetric, _ServoTerms
from manipla.sim.task_frame import HybridLaw, pose_error

from .conftest import one_arm, translation

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
six = st.lists(finite, min_size=6, max_size=6).map(np.array)


def numpy_wrench(model, data, arm):
    """The wrist statics as numpy writes them (see sim.sensors)."""
    site_rot = data.site_xmat[arm.ft_site].reshape(3, 3)
    force = site_rot @ data.sensordata[arm.force_adr : arm.force_adr + 3]
    torque = site_rot @ data.sensordata[arm.torque_adr : arm.torque_adr + 3]
    weight = model.body_subtreemass[arm.gripper] * model.opt.gravity
    sensor, tool = data.site_xpos[arm.ft_site], data.site_xpos[arm.tool_site]
    force = force + weight
    torque = torque + np.cross(data.subtree_com[arm.gripper] - sensor, weight) + np.cross(sensor - tool, force)
    tool_rot = data.site_xmat[arm.tool_site].reshape(3, 3)
    return np.concatenate([tool_rot.T @ force, tool_rot.T @ torque])


def test_the_wrist_sensor_reads_what_numpy_computes_and_follows_the_models_gravity():
    block = Box("block", [0.15, 0.15, 0.1], translation(0.67, 0.0, 0.755))
    scene, edp = one_arm("irp6_6dof", blocks=[block])
    start = edp.state().tool_pose
    edp.task(
        TaskFrameCommand(start, (POSITION, POSITION, FORCE, POSITION, POSITION, POSITION), start, [0, 0, 20.0, 0, 0, 0])
    )
    readings = []
    for k in range(150):  # pressing into the block: forces and torques on every axis
        if k == 100:
            scene.model.opt.gravity[:] = [0.0, 0.0, -5.0]
        scene.step(0.002)
        readings.append((edp.wrench(), numpy_wrench(scene.model, scene.data, edp.arm)))
    assert max(abs(r[2]) for r, _ in readings) > 5.0  # it did press
    assert all(np.array_equal(fast, plain) for fast, plain in readings)


@settings(max_examples=200, deadline=None)
@given(q=six, qd=six, qdd=six, t=st.floats(0.0, 0.01))
def test_the_servo_terms_give_the_numpy_acceleration(q, qd, qdd, t):
    kp, kd = 1600.0, 80.0
    terms = _ServoTerms.of(0.0, q.tolist(), qd.tolist(), qdd.tolist(), kp, kd)
    measured_q, measured_qd = q[::-1] * 0.5, qd[::-1] * 0.5
    c0, c1, c2 = qdd + kd * qd + kp * q, kd * qdd + kp * qd, 0.5 * kp * qdd
    plain = c0 + t * (c1 + t * c2) - kd * measured_qd - kp * measured_q
    fast = terms.acceleration(t, measured_q.tolist(), measured_qd.tolist(), kp, kd)
    assert np.array_equal(np.array(fast), plain)


def numpy_law(command, gains, integral, pose, twist, measured, dt):
    """The hybrid law as vectors (see sim.task_frame)."""
    rot = command.frame[:3, :3]
    force_axes = np.array([s == FORCE for s in command.selection])
    target_rot = command.target_pose[:3, :3] @ pose[:3, :3].T
    error_world = np.concatenate(
        [command.target_pose[:3, 3] - pose[:3, 3], Rotation.from_matrix(target_rot).as_rotvec()]
    )
    error = np.concatenate([rot.T @ error_world[:3], rot.T @ error_world[3:]])
    velocity = np.concatenate([rot.T @ twist[:3], rot.T @ twist[3:]])
    spring = gains.bandwidth**2 * error - 2.0 * gains.bandwidth * velocity
    accel = np.where(force_axes, -gains.force_damping * velocity, spring)
    force_error = np.where(force_axes, command.target_wrench - measured, 0.0)
    integral = np.clip(integral + gains.force_ki * force_error * dt, -gains.integral_limit, gains.integral_limit)
    push = command.target_wrench + gains.force_kp * force_error + integral
    return accel, np.where(force_axes, push, 0.0), integral


@settings(max_examples=200, deadline=None)
@given(
    twist=six,
    measured=six,
    wrench=six,
    integral=six,
    axes=st.lists(st.booleans(), min_size=6, max_size=6),
    turn=st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3),
    shift=st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3),
)
def test_the_task_frame_law_gives_the_numpy_law(twist, measured, wrench, integral, axes, turn, shift):
    frame = translation(0.5, 0.1, 0.9)
    frame[:3, :3] = Rotation.from_rotvec(turn).as_matrix()
    pose = frame.copy()
    pose[:3, 3] += shift
    pose[:3, :3] = Rotation.from_rotvec(np.array(shift) * 3.0).as_matrix() @ frame[:3, :3]
    command = TaskFrameCommand(frame, tuple(FORCE if a else POSITION for a in axes), frame, wrench)
    gains = HybridGains(bandwidth=np.array([30.0, 31.0, 32.0, 33.0, 34.0, 120.0]))
    law = HybridLaw(command, gains, integral.copy())
    accel, push = law.step(pose, twist, measured, 0.001)
    plain_accel, plain_push, plain_integral = numpy_law(command, gains, integral, pose, twist, measured, 0.001)
    assert np.array_equal(accel, plain_accel) and np.array_equal(push, plain_push)
    assert np.array_equal(law.integral, plain_integral)


@settings(max_examples=300, deadline=None)
@given(rank=st.sampled_from([5, 6]), seed=st.integers(0, 2**32 - 1), scale=st.floats(0.01, 100.0))
def test_the_drivers_pseudo_inverse_is_numpys(rank, seed, scale):
    basis = np.random.default_rng(seed).standard_normal((6, rank)) * scale
    inertia = basis @ basis.T  # a 5-DOF arm's task-space matrix is singular
    assert np.array_equal(_pinv_symmetric(inertia, 1e-8), np.linalg.pinv(inertia, rcond=1e-8, hermitian=True))


@settings(max_examples=300, deadline=None)
@given(
    turn=st.lists(st.floats(-3.1, 3.1), min_size=3, max_size=3),
    small=st.lists(st.floats(-0.2, 0.2), min_size=3, max_size=3),
)
def test_the_pose_error_is_scipys_rotation_vector(turn, small):
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_rotvec(turn).as_matrix()
    target = np.eye(4)
    target[:3, :3] = Rotation.from_rotvec(small).as_matrix() @ pose[:3, :3]
    plain = Rotation.from_matrix(target[:3, :3] @ pose[:3, :3].T).as_rotvec()
    assert np.array_equal(pose_error(target, pose)[3:], plain)
