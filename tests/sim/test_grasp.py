import numpy as np
import pytest

from manipla.sim import Box, grasp, is_grasped, release

from .conftest import DOWN, one_arm, translation


def cube_position(scene):
    return scene.data.xpos[scene.model.body("cube").id].copy()


def test_welded_cube_follows_the_gripper_and_falls_when_released():
    # The cube sits just under the gripper's tip (tool point 0.905 m, tip 0.865 m).
    cube = Box("cube", [0.03] * 3, translation(0.67, 0.0, 0.835), mass=0.3)
    scene, edp = one_arm("irp6_6dof", objects=[cube])
    grasp(scene, "arm", "cube")
    assert is_grasped(scene, "arm", "cube")
    scene.step(0.05)
    before = np.linalg.inv(edp.state().tool_pose) @ np.append(cube_position(scene), 1)
    q0, q1 = DOWN["irp6_6dof"], DOWN["irp6_6dof"] + [0.6, -0.3, 0.3, 0.3, 0.2, 0.4]
    while scene.time < 1.6:
        s = min(scene.time / 1.5, 1.0)
        edp.move_joints(q0 + (q1 - q0) * (3 * s**2 - 2 * s**3))
        scene.step(0.002)
    moved = np.linalg.norm(cube_position(scene) - translation(0.67, 0, 0.835)[:3, 3])
    after = np.linalg.inv(edp.state().tool_pose) @ np.append(cube_position(scene), 1)
    assert moved > 0.4  # it travelled with the arm ...
    assert np.linalg.norm(after - before) < 1e-3  # ... fixed in the gripper frame
    assert edp.state().wrench[2] == pytest.approx(-0.3 * 9.81, abs=0.3)  # its weight is felt

    release(scene, "arm", "cube")
    height = cube_position(scene)[2]
    scene.step(0.2)
    assert cube_position(scene)[2] < height - 0.15


def test_grasping_an_unknown_object_raises_value_error(pair):
    with pytest.raises(ValueError, match="no graspable object 'block'"):
        grasp(pair, "left", "block")
    with pytest.raises(ValueError, match="no arm 'middle'"):
        grasp(pair, "middle", "cube")
