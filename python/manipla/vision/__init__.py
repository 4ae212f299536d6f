"""Localize: finding the cube and reading its state from camera images (OpenCV).

`localize(frames)` takes calibrated frames that together show the six
faces and returns a `LocalizeResult`: the cube's pose, the 54 facelets
with a confidence each, and a status that is OK only for a legal state
read with confidence. `see(world)` renders the simulated cell's vision
cameras and localizes; tests compare its result with the simulation's
ground truth, which vision never reads.
"""

from .camera import PinholeCamera
from .geometry import CubeGeometry
from .lighting import LIGHTINGS, Lighting
from .localize import localize
from .look import look, see
from .pose import pose_error
from .result import LocalizeResult, Status
from .views import Frame

__all__ = [
    "LIGHTINGS",
    "CubeGeometry",
    "Frame",
    "Lighting",
    "LocalizeResult",
    "PinholeCamera",
    "Status",
    "localize",
    "look",
    "pose_error",
    "see",
]
