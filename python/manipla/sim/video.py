"""Videos of a simulation: frames from the offscreen renderer at a fixed rate of simulated time.

A recorder is called with the scene's time and data (every physics step,
say) and renders a frame whenever another 1/fps of simulated time has
passed, from a free viewpoint (look-at point, distance, azimuth,
elevation) rather than a scene camera, so a video can frame the work while
the cell's own cameras keep their places. MP4 goes through OpenCV frame by
frame; a GIF keeps its frames (each reduced to a 256-colour palette) until
`close`, when Pillow writes them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from .gl import RenderingUnavailable, ensure_backend

FORMATS = (".mp4", ".gif")


@dataclass(frozen=True)
class Viewpoint:
    lookat: tuple[float, float, float]
    distance: float = 0.9  # m
    azimuth: float = 120.0  # deg
    elevation: float = -25.0  # deg

    def camera(self) -> mujoco.MjvCamera:
        camera = mujoco.MjvCamera()
        camera.lookat[:] = self.lookat
        camera.distance, camera.azimuth, camera.elevation = self.distance, self.azimuth, self.elevation
        return camera


def check_video_path(path: str | Path) -> Path:
    """The path, if it names a format the recorder writes and a folder that exists."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise ValueError(f"--video: {path.name} must end in .mp4 or .gif")
    if not path.parent.is_dir():
        raise ValueError(f"--video: folder {path.parent} does not exist")
    return path


class VideoRecorder:
    """Renders `model`'s scene from `viewpoint` every 1/fps s of simulated time into `path`."""

    def __init__(
        self,
        path: str | Path,
        model: mujoco.MjModel,
        viewpoint: Viewpoint,
        fps: float = 20.0,
        width: int = 480,
        height: int = 360,
    ):
        self.path = check_video_path(path)
        if not 1 <= fps <= 60:
            raise ValueError(f"video fps: {fps} is not between 1 and 60")
        ensure_backend()
        try:
            self._renderer = mujoco.Renderer(model, height, width)
        except Exception as exc:  # GL failures surface as assorted exception types
            raise RenderingUnavailable(f"renderer failed: {exc}") from exc
        self._camera = viewpoint.camera()
        self._period = 1.0 / fps
        self._next = 0.0
        self.frames = 0
        self._gif: list = []
        self._mp4 = None
        if self.path.suffix.lower() == ".mp4":
            import cv2

            self._mp4 = cv2.VideoWriter(str(self.path), cv2.VideoWriter.fourcc(*"mp4v"), fps, (width, height))
            if not self._mp4.isOpened():
                raise RenderingUnavailable(f"OpenCV cannot write MP4 to {self.path}")
        self._fps = fps

    def __call__(self, time: float, data: mujoco.MjData) -> None:
        if time + 1e-9 < self._next:
            return
        self._next = time + self._period
        self._renderer.update_scene(data, camera=self._camera)
        self._add(self._renderer.render())

    def _add(self, frame: np.ndarray) -> None:
        self.frames += 1
        if self._mp4 is not None:
            self._mp4.write(np.ascontiguousarray(frame[:, :, ::-1]))  # OpenCV wants BGR
        else:
            from PIL import Image

            self._gif.append(Image.fromarray(frame).quantize(colors=256, method=Image.Quantize.MEDIANCUT))

    def close(self) -> Path:
        """Finish the file; returns its path."""
        if self._mp4 is not None:
            self._mp4.release()
        elif self._gif:
            self._gif[0].save(
                self.path,
                save_all=True,
                append_images=self._gif[1:],
                duration=round(1000 * self._period),
                loop=0,
                optimize=False,
            )
        self._renderer.close()
        return self.path


__all__ = ["FORMATS", "VideoRecorder", "Viewpoint", "check_video_path"]
