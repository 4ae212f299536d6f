import numpy as np
import pytest

from .conftest import DOWN, one_arm, quintic

PERIOD = 0.002  # the caller's control period (2 physics steps)


@pytest.mark.parametrize("robot", ["irp6_5dof", "irp6_6dof"])
def test_position_mode_tracks_a_quintic_within_1e_3_rad(robot):
    """Tolerance: max |q - q_ref| < 1e-3 rad during the 2 s move, < 1e-5 rad
    0.5 s after it ends (measured: ~3e-5 rad during, ~0 after)."""
    scene, edp = one_arm(robot)
    q0 = DOWN[robot]
    q1 = q0 + np.array([0.8, -0.5, 0.4, 0.6, 0.5, -0.7])[: len(q0)]
    errors = []
    while scene.time < 2.5 - 1e-9:
        edp.move_joints(*quintic(q0, q1, 2.0, scene.time))
        scene.step(PERIOD)
        errors.append(np.abs(edp.state().q - quintic(q0, q1, 2.0, scene.time)[0]).max())
    assert max(errors) < 1e-3
    assert max(errors[-50:]) < 1e-5
    assert edp.state().mode == "position"


def test_hold_keeps_the_arm_still_against_gravity():
    scene, edp = one_arm("irp6_6dof")
    scene.set_joints("arm", DOWN["irp6_6dof"] + [0.3, -0.4, 0.2, 0.5, 0.3, 0.1])
    edp.hold()
    q = edp.state().q
    scene.step(0.5)
    assert np.abs(edp.state().q - q).max() < 1e-6


@pytest.mark.parametrize(
    "target, message",
    [
        (np.zeros(4), "length 5"),
        (np.array([0, 1.5, -1.5, np.nan, 0]), "NaN"),
        (np.array([0, 1.5, -1.5, 0, 9.0]), "outside the joint range.*wrist_roll"),
    ],
)
def test_bad_joint_targets_raise_value_error(target, message):
    _, edp = one_arm("irp6_5dof")
    with pytest.raises(ValueError, match=message):
        edp.move_joints(target)


def test_bad_feed_forward_raises_value_error():
    _, edp = one_arm("irp6_5dof")
    with pytest.raises(ValueError, match="joint velocity"):
        edp.move_joints(DOWN["irp6_5dof"], qd=[np.inf, 0, 0, 0, 0])
