"""A calibrated pinhole camera: intrinsics and pose, and projection of world points.

Camera frame as OpenCV's: x right, y down in the image, z along the line of
sight. `pose` is ^wT_c.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics `matrix` (3×3), image `size` (width, height), `pose` ^wT_c (4×4)."""

    matrix: np.ndarray
    size: tuple[int, int]
    pose: np.ndarray

    @classmethod
    def from_fovy(cls, fovy_deg: float, size: tuple[int, int], pose: np.ndarray) -> PinholeCamera:
        """Square pixels, principal point at the image centre (what an OpenGL frustum renders)."""
        width, height = size
        f = (height / 2) / np.tan(np.radians(fovy_deg) / 2)
        # OpenCV puts pixel centres at whole coordinates, OpenGL at halves.
        matrix = np.array([[f, 0, (width - 1) / 2], [0, f, (height - 1) / 2], [0, 0, 1.0]])
        return cls(matrix, (width, height), np.asarray(pose, float))

    @property
    def position(self) -> np.ndarray:
        return self.pose[:3, 3]

    def world_to_camera(self) -> tuple[np.ndarray, np.ndarray]:
        """(R, t) with x_c = R·x_w + t (what OpenCV calls the extrinsics)."""
        rotation = self.pose[:3, :3].T
        return rotation, -rotation @ self.pose[:3, 3]

    def project(self, points: np.ndarray) -> np.ndarray:
        """(n, 2) pixel coordinates of (n, 3) world points."""
        rotation, t = self.world_to_camera()
        camera = points @ rotation.T + t
        pixels = camera @ self.matrix.T
        return pixels[:, :2] / pixels[:, 2:3]
