"""Simulated exteroceptive sensors: the wrist force/torque sensor and a camera.

Wrench convention (used by the whole package): the wrench the **tool exerts
on its environment**, forces in N and torques in N·m about the tool point,
both in **tool-frame axes** — pressing the tool along its +z gives +Fz.

The MuJoCo ``force``/``torque`` pair at the wrist centre reads what the wrist
exerts on the gripper. The gripper's own weight is subtracted (static
compensation from its mass and centre of mass); its inertial forces are not,
so readings during fast motion carry ``m·a`` of the 1.5 kg gripper. A grasped
object hangs on the gripper through its weld, so its weight *is* felt — as it
would be by a real wrist sensor.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .gl import RenderingUnavailable, ensure_backend
from .scene import CAMERA, Arm


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b for 3-vectors (numpy's cross costs ~15 µs, and an EDP reads the wrench every period)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def wrist_wrench(model: mujoco.MjModel, data: mujoco.MjData, arm: Arm) -> np.ndarray:
    """6-vector [F; τ]: the tool's wrench on the environment, tool frame, gravity compensated."""
    site_rot = data.site_xmat[arm.ft_site].reshape(3, 3)
    force = site_rot @ data.sensordata[arm.force_adr:arm.force_adr + 3]
    torque = site_rot @ data.sensordata[arm.torque_adr:arm.torque_adr + 3]
    weight = model.body_subtreemass[arm.gripper] * model.opt.gravity
    sensor = data.site_xpos[arm.ft_site]
    lever = data.subtree_com[arm.gripper] - sensor
    # Statics of the gripper: wrist + weight + environment = 0, so the tool's
    # push on the environment is (wrist force + weight), likewise for torques.
    force = force + weight
    torque = torque + _cross(lever, weight)
    tool = data.site_xpos[arm.tool_site]
    torque = torque + _cross(sensor - tool, force)
    tool_rot = data.site_xmat[arm.tool_site].reshape(3, 3)
    return np.concatenate([tool_rot.T @ force, tool_rot.T @ torque])


class Camera:
    """Offscreen RGB renderer of a scene camera (``overview`` by default).

    Raises :class:`RenderingUnavailable` (with the reason) when no GL backend
    works here; nothing else in the package needs GL.
    """

    def __init__(self, model: mujoco.MjModel, width: int = 320, height: int = 240,
                 camera: str = CAMERA):
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            raise ValueError(f"no camera named {camera!r} in the model")
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise ValueError(f"image {width}x{height} exceeds the offscreen buffer "
                             f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}")
        self.backend = ensure_backend()
        try:
            self._renderer = mujoco.Renderer(model, height, width)
        except Exception as exc:  # GL failures surface as assorted exception types
            raise RenderingUnavailable(f"{self.backend}: renderer failed: {exc}") from exc
        self.camera = camera

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """An (height, width, 3) uint8 image of the current state."""
        self._renderer.update_scene(data, camera=self.camera)
        return self._renderer.render().copy()

    def close(self) -> None:
        self._renderer.close()

    def __enter__(self) -> Camera:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["Camera", "RenderingUnavailable", "wrist_wrench"]
