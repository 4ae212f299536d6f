"""Grasp synthesis for a two-finger parallel gripper on a cube.

For each of the 6 faces there are 8 grasp configurations (the seed's count):
the gripper approaches along the inward face normal with its jaws closing
along one of the face's two in-plane axes, turned by 0°, 90°, 180° or 270°
about the normal (roll), and goes in one layer deep (frame F_f1: the jaws
hold only the face's layer) or two layers deep (F_f2: the face's layer and
the middle one). Roll 0 and 180° hold the same cubies but differ by π in
the wrist-roll joint, which decides whether a ±180° turn fits its limits.

The grasp frame: z along the inward normal, x along the jaw closing axis,
origin on the normal at the depth of the gripped layers' middle
(s/3 from the centre for one layer, s/6 for two). ^o_fT is grasp_frame().
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .orientation import FACES, NORMALS, quarter_rotation

# A reference in-plane axis per face (roll 0 closes the jaws along it).
_REFERENCE_JAW = {"U": (1, 0, 0), "D": (1, 0, 0), "R": (0, 1, 0), "L": (0, 1, 0), "F": (1, 0, 0), "B": (1, 0, 0)}


@dataclass(frozen=True, order=True)
class Grasp:
    """Gripper pose on the cube: face approached, roll quarter (0–3), layers held (1 or 2)."""

    face: str
    roll: int
    depth: int

    def __post_init__(self):
        if self.face not in FACES or self.roll not in range(4) or self.depth not in (1, 2):
            raise ValueError(f"invalid grasp {self.face}/{self.roll}/{self.depth}")

    @property
    def name(self) -> str:
        return f"{self.face}{self.roll * 90}/{self.depth}"

    def rolled(self, quarters: int) -> Grasp:
        """The same grasp after the held layer turned by quarters·90° about the
        outward normal (the gripper turns with it)."""
        return Grasp(self.face, (self.roll - quarters) % 4, self.depth)

    def with_depth(self, depth: int) -> Grasp:
        return Grasp(self.face, self.roll, depth)

    def jaw_axis(self) -> np.ndarray:
        """Cube-frame unit vector along which the jaws close."""
        normal = NORMALS[self.face]
        return quarter_rotation(-normal, self.roll) @ np.array(_REFERENCE_JAW[self.face])


ALL_GRASPS: tuple[Grasp, ...] = tuple(Grasp(f, r, d) for f in FACES for r in range(4) for d in (1, 2))


def grasp_frame(grasp: Grasp, size: float) -> np.ndarray:
    """^o_fT: the 4×4 pose of the grasp frame in the cube frame."""
    normal = NORMALS[grasp.face].astype(float)
    z = -normal
    x = grasp.jaw_axis().astype(float)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = normal * size * (0.5 - grasp.depth / 6)
    return T


def compatible(a: Grasp, b: Grasp, size: float, jaw_width: float) -> bool:
    """Can two grippers hold the cube at once with these grasps?

    They need different faces; neither may close its jaws on the face the
    other approaches (its palm is there); where both touch the same side
    face, the two jaw strips (each of width jaw_width, running from the
    approached face inward over the gripped layers) must not overlap.
    """
    if a.face == b.face:
        return False
    na, nb = NORMALS[a.face], NORMALS[b.face]
    ja, jb = a.jaw_axis(), b.jaw_axis()
    if abs(ja @ nb) or abs(jb @ na):
        return False
    if np.array_equal(na, -nb):
        return True
    # Adjacent faces: both jaws close along the third axis, on the same two
    # side faces, and their strips cross near those faces' centres.
    reach_a = size / 2 - a.depth * size / 3  # strip of a spans normal_a coordinate ≥ reach_a
    reach_b = size / 2 - b.depth * size / 3
    half = jaw_width / 2
    # a's strip: |coord_b| < half, coord_a ∈ [reach_a, s/2]; b's: |coord_a| < half, coord_b ∈ [reach_b, s/2].
    return not (reach_a < half and reach_b < half)
