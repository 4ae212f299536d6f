"""Pictures of what Localize saw: each frame with the stickers it read outlined in their class's
colour, doubtful ones in magenta with their margin."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from .geometry import CubeGeometry
from .result import LocalizeResult
from .views import Frame

_BGR = {
    "U": (255, 255, 255),
    "R": (40, 40, 220),
    "F": (60, 170, 0),
    "D": (0, 215, 255),
    "L": (0, 120, 255),
    "B": (200, 80, 0),
}
_DOUBT = (255, 0, 255)


def annotated(
    frames: Sequence[Frame], result: LocalizeResult, geometry: CubeGeometry = CubeGeometry()
) -> dict[str, np.ndarray]:
    """Per view, a BGR image (OpenCV's order, ready for `cv2.imwrite`) with the read stickers drawn."""
    pictures = {f.view: cv2.cvtColor(f.image, cv2.COLOR_RGB2BGR) for f in frames}
    if result.pose is None or result.facelets is None:
        return pictures
    frame_of = {f.view: f for f in frames}
    rotation, origin = result.pose[:3, :3], result.pose[:3, 3]
    for face, view in result.faces_seen.items():
        picture, camera = pictures[view], frame_of[view].camera
        for index, position in geometry.stickers[face]:
            outline = camera.project(geometry.outline(position, face) @ rotation.T + origin)
            doubtful = index in result.doubtful
            colour = _DOUBT if doubtful else _BGR[result.facelets[index]]
            cv2.polylines(picture, [np.round(outline).astype(np.int32)], True, colour, 2 if doubtful else 1)
            if doubtful:
                x, y = np.round(outline.mean(axis=0)).astype(int)
                cv2.putText(
                    picture,
                    f"{result.confidence[index]:.0f}",
                    (x - 8, y + 4),
                    cv2.FONT_HERSHEY_SIMPLEX,
                    0.35,
                    _DOUBT,
                    1,
                )
    return pictures
