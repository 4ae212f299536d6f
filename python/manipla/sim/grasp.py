"""Grasping by toggling the pre-declared weld between a gripper and an object.

The weld is activated at the *current* relative pose, so the object does not
jump: it stays where the gripper holds it, then follows the gripper.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .scene import DualArmScene, grasp_name


def _weld(scene: DualArmScene, arm: str, obj: str) -> int:
    scene.arm(arm)
    if obj not in scene.objects:
        raise ValueError(f"no graspable object {obj!r}; objects: {', '.join(scene.objects)}")
    return mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_EQUALITY, grasp_name(arm, obj))


def grasp(scene: DualArmScene, arm: str, obj: str) -> None:
    """Weld ``obj`` to ``arm``'s gripper where it is now."""
    eq = _weld(scene, arm, obj)
    model, data = scene.model, scene.data
    gripper, body = model.eq_obj1id[eq], model.eq_obj2id[eq]
    mujoco.mj_kinematics(model, data)
    rot = data.xmat[gripper].reshape(3, 3)
    relpos = rot.T @ (data.xpos[body] - data.xpos[gripper])
    relquat = np.zeros(4)
    inverse = np.zeros(4)
    mujoco.mju_negQuat(inverse, data.xquat[gripper])
    mujoco.mju_mulQuat(relquat, inverse, data.xquat[body])
    # Weld data: anchor (3, on the object), relative pose of the object in the
    # gripper frame (3 + 4), torque scale.
    model.eq_data[eq, :11] = np.concatenate([np.zeros(3), relpos, relquat, [1.0]])
    data.eq_active[eq] = 1


def release(scene: DualArmScene, arm: str, obj: str) -> None:
    scene.data.eq_active[_weld(scene, arm, obj)] = 0


def is_grasped(scene: DualArmScene, arm: str, obj: str) -> bool:
    return bool(scene.data.eq_active[_weld(scene, arm, obj)])
