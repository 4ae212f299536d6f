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


def _cross(a, b) -> list[float]:
    """a × b for 3-vectors as floats (the same products and differences numpy's would take, at a
    tenth of its cost on vectors this short)."""
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


class WristSensor:
    """One arm's wrist force/torque reading, with the model's and the data's rows looked up once.

    The EDP reads the wrench every period and its task-frame law every physics
    step, so the per-read cost matters; the views taken here are MuJoCo's own
    arrays (a change to the model's gravity shows through them). The rotation
    by the sensor site's frame stays a numpy product (BLAS rounds that one its
    own way); the rest is the same sums and products on floats, which round as
    numpy's do, so the reading is the one numpy gives to the last bit."""

    def __init__(self, model: mujoco.MjModel, arm: Arm):
        self.arm = arm
        self._gravity, self._mass = model.opt.gravity, model.body_subtreemass
        self._data: mujoco.MjData | None = None

    def _bind(self, data: mujoco.MjData) -> None:
        arm = self.arm
        self._data = data
        self._site_rot = data.site_xmat[arm.ft_site].reshape(3, 3)
        readings = data.sensordata
        # force and torque as two rows, a view when they lie side by side (as scene declares them)
        self._pair = (
            readings[arm.force_adr : arm.force_adr + 6].reshape(2, 3) if arm.torque_adr == arm.force_adr + 3 else None
        )
        self._force = readings[arm.force_adr : arm.force_adr + 3]
        self._torque = readings[arm.torque_adr : arm.torque_adr + 3]
        self._sensor, self._tool = data.site_xpos[arm.ft_site], data.site_xpos[arm.tool_site]
        self._com = data.subtree_com[arm.gripper]
        self._tool_rot = data.site_xmat[arm.tool_site]

    def read(self, data: mujoco.MjData) -> np.ndarray:
        """6-vector [F; τ]: the tool's wrench on the environment, tool frame, gravity compensated."""
        if data is not self._data:
            self._bind(data)
        if self._pair is not None:  # one call for both, which rounds as the two products do
            force, torque = np.matvec(self._site_rot, self._pair).tolist()
        else:
            force, torque = (self._site_rot @ self._force).tolist(), (self._site_rot @ self._torque).tolist()
        mass = float(self._mass[self.arm.gripper])
        weight = [mass * g for g in self._gravity.tolist()]
        sensor, tool, com = self._sensor.tolist(), self._tool.tolist(), self._com.tolist()
        lever = [c - s for c, s in zip(com, sensor)]
        # Statics of the gripper: wrist + weight + environment = 0, so the tool's
        # push on the environment is (wrist force + weight), likewise for torques.
        force = [f + w for f, w in zip(force, weight)]
        torque = [t + c for t, c in zip(torque, _cross(lever, weight))]
        torque = [t + c for t, c in zip(torque, _cross([s - t for s, t in zip(sensor, tool)], force))]
        rot = self._tool_rot.tolist()
        return np.array(_back(rot, force) + _back(rot, torque))


def _back(rot: list[float], v: list[float]) -> list[float]:
    """Rᵀv for R given row by row (9 floats): v's dot product with each column of R."""
    return [
        rot[0] * v[0] + rot[3] * v[1] + rot[6] * v[2],
        rot[1] * v[0] + rot[4] * v[1] + rot[7] * v[2],
        rot[2] * v[0] + rot[5] * v[1] + rot[8] * v[2],
    ]


def wrist_wrench(model: mujoco.MjModel, data: mujoco.MjData, arm: Arm) -> np.ndarray:
    """6-vector [F; τ]: the tool's wrench on the environment, tool frame, gravity compensated."""
    return WristSensor(model, arm).read(data)


class Camera:
    """Offscreen RGB renderer of a scene camera (``overview`` by default).

    Raises :class:`RenderingUnavailable` (with the reason) when no GL backend
    works here; nothing else in the package needs GL.
    """

    def __init__(self, model: mujoco.MjModel, width: int = 320, height: int = 240, camera: str = CAMERA):
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            raise ValueError(f"no camera named {camera!r} in the model")
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise ValueError(
                f"image {width}x{height} exceeds the offscreen buffer "
                f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}"
            )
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


__all__ = ["Camera", "RenderingUnavailable", "WristSensor", "wrist_wrench"]
