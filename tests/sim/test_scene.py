import numpy as np
import pytest

from manipla.robots.model import RobotModel
from manipla.sim import DualArmScene

from .conftest import translation


def test_scene_has_each_arms_joints_sensors_welds_and_camera(pair):
    model = pair.model
    assert pair.arms["left"].joint_names == ["waist", "shoulder", "elbow", "wrist_pitch", "wrist_roll"]
    assert pair.arms["right"].joint_names == ["waist", "shoulder", "elbow", "wrist_pitch", "wrist_yaw", "wrist_roll"]
    assert model.nq == 5 + 6 + 7  # two arms and one free cube
    sensors = {model.sensor(i).name for i in range(model.nsensor)}
    assert sensors == {f"{arm}/wrist_{kind}" for arm in ("left", "right") for kind in ("force", "torque")}
    welds = {model.equality(i).name for i in range(model.neq)}
    assert welds == {"grasp:left:cube", "grasp:right:cube"}
    assert not pair.data.eq_active.any()
    assert model.camera("overview").id >= 0
    assert model.opt.timestep == pytest.approx(1e-3)


def test_arms_have_the_planners_kinematics_at_their_base_pose(pair):
    """MuJoCo's tool pose = base pose × Pinocchio's FK of the same MJCF."""
    rng = np.random.default_rng(7)
    for name, arm in pair.arms.items():
        robot = RobotModel.shipped(arm.robot)
        q = rng.uniform(robot.limits.lower, robot.limits.upper)
        pair.set_joints(name, q)
        expected = arm.base @ robot.kinematics().tool_pose(q)
        assert np.allclose(pair.data.site_xpos[arm.tool_site], expected[:3, 3], atol=1e-9)
        assert np.allclose(pair.data.site_xmat[arm.tool_site].reshape(3, 3), expected[:3, :3], atol=1e-9)


def test_step_rejects_a_period_that_is_not_whole_physics_steps(pair):
    with pytest.raises(ValueError, match="multiple of the timestep"):
        pair.step(0.0015)


@pytest.mark.parametrize(
    "arms, message",
    [
        ([("irp6_7dof", np.eye(4))], "unknown robot 'irp6_7dof'"),
        ([("irp6_5dof", np.eye(3))], "expected a 4x4 pose"),
        ([("irp6_5dof", np.eye(4), "a"), ("irp6_6dof", translation(1, 0, 0), "a")], "unique"),
        ([], "at least one arm"),
    ],
)
def test_bad_scene_inputs_raise_value_error(arms, message):
    with pytest.raises(ValueError, match=message):
        DualArmScene.build(arms)
