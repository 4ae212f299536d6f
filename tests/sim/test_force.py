import mujoco
import numpy as np
import pytest

from manipla.sim import FORCE, POSITION, Box, TaskFrameCommand

from .conftest import DOWN, one_arm, translation

TARGET = 20.0  # N, along the tool's z (straight down into the block)


def contact_force_on(scene, body):
    """World force the environment exerts on ``body`` through contacts."""
    total = np.zeros(3)
    for i, contact in enumerate(scene.data.contact):
        owners = (scene.model.geom_bodyid[contact.geom1], scene.model.geom_bodyid[contact.geom2])
        if body not in owners:
            continue
        local = np.zeros(6)
        mujoco.mj_contactForce(scene.model, scene.data, i, local)
        world = contact.frame.reshape(3, 3).T @ local[:3]  # force on geom2
        total += world if owners[1] == body else -world
    return total


def press(robot):
    # The block's top is 1 cm below the gripper's tip (capsule end 4 cm past the tool point).
    block = Box("block", [0.15, 0.15, 0.1], translation(0.67, 0.0, 0.755))
    scene, edp = one_arm(robot, blocks=[block])
    scene.step(0.1)
    start = edp.state().tool_pose
    selection = (POSITION, POSITION, FORCE, POSITION, POSITION, POSITION)
    edp.task(
        TaskFrameCommand(frame=start, selection=selection, target_pose=start, target_wrench=[0, 0, TARGET, 0, 0, 0])
    )
    log = []
    while scene.time < 1.6 - 1e-9:
        scene.step(0.002)
        log.append(edp.state())
    return scene, edp, start, log


@pytest.mark.parametrize("robot", ["irp6_5dof", "irp6_6dof"])
def test_force_mode_holds_20_newtons_and_the_other_axes_still(robot):
    """Tolerance after 0.8 s of contact: |Fz - 20| < 0.5 N, the other axes
    within 0.5 mm and 5 mrad of the start pose (measured: 4e-5 N, 1e-5 m)."""
    scene, edp, start, log = press(robot)
    settled = [s for s in log if s.time > 1.0]
    forces = np.array([s.wrench[2] for s in settled])
    assert np.abs(forces - TARGET).max() < 0.5
    for state in settled:
        offset = start[:3, :3].T @ (state.tool_pose[:3, 3] - start[:3, 3])
        assert np.abs(offset[:2]).max() < 5e-4
        turn = start[:3, :3].T @ state.tool_pose[:3, :3]
        assert np.arccos(np.clip((np.trace(turn) - 1) / 2, -1, 1)) < 5e-3
    assert 0.009 < offset[2] < 0.012  # down (tool +z) across the 1 cm gap, not through
    assert edp.state().mode == "task"


def test_wrist_sensor_reads_the_contact_force():
    """The compensated wrist reading equals the contact force MuJoCo applies."""
    scene, edp, _, _ = press("irp6_6dof")
    state = edp.state()
    push = state.tool_pose[:3, :3] @ state.wrench[:3]
    from_contacts = -contact_force_on(scene, scene.arms["arm"].gripper)
    assert np.linalg.norm(from_contacts) > 15.0
    assert np.allclose(push, from_contacts, atol=0.2)


def test_wrist_reading_is_zero_in_free_space_in_any_posture():
    """Gravity compensation: no contact, arm at rest → no wrench (< 1e-3)."""
    scene, edp = one_arm("irp6_6dof")
    for offset in ([0.3, -0.4, 0.2, 0.5, 0.3, 0.1], [-0.5, 0.2, 0.3, -0.9, -0.6, 1.2]):
        scene.set_joints("arm", DOWN["irp6_6dof"] + offset)
        edp.hold()
        scene.step(0.05)
        assert np.abs(edp.state().wrench).max() < 1e-3


@pytest.mark.parametrize(
    "change, message",
    [
        ({"selection": (POSITION,) * 5}, "expected 6"),
        ({"selection": (POSITION,) * 5 + ("push",)}, "expected 6"),
        ({"target_wrench": [0, 0, np.nan, 0, 0, 0]}, "NaN"),
        ({"target_wrench": [0, 0, 20]}, "length 6"),
        ({"frame": np.diag([1.0, 1.0, -1.0, 1.0])}, "rigid transform"),
    ],
)
def test_bad_task_commands_raise_value_error(change, message):
    args = dict(frame=np.eye(4), selection=(POSITION,) * 6, target_pose=np.eye(4), target_wrench=np.zeros(6)) | change
    with pytest.raises(ValueError, match=message):
        TaskFrameCommand(**args)
