import numpy as np
import pytest

from manipla.sim import Box, DualArmScene, EffectorDriver

# Tool pointing straight down, 0.905 m above the floor, 0.67 m in front of the base.
DOWN = {
    "irp6_5dof": np.array([0.0, np.pi / 2, -np.pi / 2, 0.0, 0.0]),
    "irp6_6dof": np.array([0.0, np.pi / 2, -np.pi / 2, 0.0, 0.0, 0.0]),
}


def translation(x, y, z):
    pose = np.eye(4)
    pose[:3, 3] = [x, y, z]
    return pose


def quintic(q0, q1, duration, t):
    """Rest-to-rest quintic: position, velocity, acceleration at time t."""
    s = np.clip(t / duration, 0.0, 1.0)
    d = q1 - q0
    return (
        q0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5),
        d * (30 * s**2 - 60 * s**3 + 30 * s**4) / duration,
        d * (60 * s - 180 * s**2 + 120 * s**3) / duration**2,
    )


def one_arm(robot, **kwargs):
    scene = DualArmScene.build([(robot, np.eye(4), "arm")], **kwargs)
    scene.set_joints("arm", DOWN[robot])
    return scene, EffectorDriver(scene, "arm")


@pytest.fixture
def pair():
    """Two arms 1.6 m apart, the right one turned to face the left."""
    right = translation(1.6, 0.0, 0.0)
    right[:3, :3] = [[-1, 0, 0], [0, -1, 0], [0, 0, 1]]
    block = Box("block", [0.1, 0.1, 0.2], translation(0.8, 0.6, 0.2))
    cube = Box("cube", [0.03] * 3, translation(0.8, -0.6, 0.03), mass=0.3)
    return DualArmScene.build(
        [("irp6_5dof", np.eye(4), "left"), ("irp6_6dof", right, "right")], objects=[cube], blocks=[block]
    )
