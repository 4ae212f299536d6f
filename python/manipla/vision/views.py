"""The vision cameras of the simulated cell: six views of the cube on its stand, one per face.

A fixed camera above sees at most three faces, and the face the cube stands
on none. The seed's robot shows each face to its camera with an arm; here
(cheaper, and the choice is documented in docs/rubik.md) the stand is
watched by six fixed cameras, one aimed at each face's centre from
`DISTANCE` m, `TILT` degrees off its normal, the one below looking up through the stand's top (in the
simulation from inside the table block, whose faces MuJoCo does not draw
from inside: a glass window in the stand). They are vision's only cameras;
the planner's overview camera is unchanged.

Each view is a MuJoCo free camera aimed at the cell's stand (the cell's
design, not the cube's pose); its pinhole model is read back from the
frustum MuJoCo renders with, so the calibration is exact. Each camera
exposes automatically: while more than `MAX_SATURATED` of its pixels clip,
it shortens its exposure by `EXPOSURE_STEP` (all light scaled alike). A
clipped orange reads as yellow. Sensor noise is Gaussian, per pixel and
channel, added after exposure.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from ..sim.gl import RenderingUnavailable, ensure_backend
from .camera import PinholeCamera
from .lighting import LIGHTINGS, Lighting, lit

DISTANCE = 0.14  # m from the face's centre: a face fills about half the image's height
TILT = 20.0  # degrees off the face's normal: a square-on view mirrors the lights into the lens
# face: (azimuth, elevation) of a MuJoCo free camera aimed at it, TILT off its normal
VIEWS = {
    "U": (90.0, -90.0 + TILT),
    "R": (180.0, -TILT),
    "F": (90.0, -TILT),
    "D": (90.0, 90.0 - TILT),
    "L": (0.0, -TILT),
    "B": (-90.0, -TILT),
}
MAX_SATURATED = 0.01  # of a view's pixels with a channel at 255
EXPOSURE_STEP = 0.7
EXPOSURE_TRIES = 4
NORMALS = {"U": (0, 0, 1), "R": (1, 0, 0), "F": (0, -1, 0), "D": (0, 0, -1), "L": (-1, 0, 0), "B": (0, 1, 0)}


@dataclass(frozen=True)
class Frame:
    """One camera image (RGB uint8) with its camera."""

    view: str
    image: np.ndarray
    camera: PinholeCamera


def _pinhole(gl_cameras, size: tuple[int, int]) -> PinholeCamera:
    """The camera MuJoCo rendered with (the mean of its two eyes, as a mono render uses)."""
    pos = np.mean([np.array(c.pos) for c in gl_cameras], axis=0)
    forward = np.array(gl_cameras[0].forward)
    up = np.array(gl_cameras[0].up)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([np.cross(forward, up), -up, forward])
    pose[:3, 3] = pos
    fovy = 2 * np.degrees(np.arctan(gl_cameras[0].frustum_top / gl_cameras[0].frustum_near))
    return PinholeCamera.from_fovy(fovy, size, pose)


def _exposed(
    renderer: mujoco.Renderer, model: mujoco.MjModel, data: mujoco.MjData, camera: mujoco.MjvCamera, lighting: Lighting
) -> np.ndarray:
    """The view at the longest exposure (of 1, EXPOSURE_STEP, …) that does not clip."""
    for k in range(EXPOSURE_TRIES):
        with lit(model, lighting, EXPOSURE_STEP**k):
            renderer.update_scene(data, camera=camera)
            image = renderer.render()
        if (image == 255).any(axis=2).mean() <= MAX_SATURATED:
            break
    return image


def render_views(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    target: Sequence[float] | np.ndarray,
    edge: float,
    size: tuple[int, int] = (320, 240),
    lighting: Lighting = LIGHTINGS["bright"],
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
    faces: str = "URFDLB",
) -> list[Frame]:
    """Images of the stand at `target` (the cube of `edge` m standing on it) from the views of
    `faces`, under `lighting`, with Gaussian sensor noise of `noise` grey levels (σ). Raises
    RenderingUnavailable (with the reason) when no GL backend renders here."""
    ensure_backend()
    width, height = size
    rng = rng if rng is not None else np.random.default_rng(0)
    frames = []
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.distance = DISTANCE
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as exc:  # GL failures surface as assorted exception types
        raise RenderingUnavailable(f"renderer failed: {exc}") from exc
    with renderer:
        for face in faces:
            camera.azimuth, camera.elevation = VIEWS[face]
            camera.lookat[:] = np.asarray(target, float) + np.asarray(NORMALS[face]) * edge / 2
            image = _exposed(renderer, model, data, camera, lighting).astype(float)
            if noise > 0:
                image += rng.normal(0.0, noise, image.shape)
            pinhole = _pinhole(renderer.scene.camera, size)
            frames.append(Frame(face, np.clip(image, 0, 255).astype(np.uint8), pinhole))
    return frames
