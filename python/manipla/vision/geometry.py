"""The known geometry of the cube: where each of the 54 stickers lies in the cube frame.

Vision knows the cube's make (its edge, the gap between cubies, how much of
a cubie face a sticker covers), never its state. The cube frame is the
puzzle cube's: +x R, +y B, +z U; facelets are numbered in Kociemba's URFDLB
order, each face read row by row as seen from outside.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..sim import puzzle_cube as pc

FACES = pc.FACES
STICKER_FRACTION = 0.82  # of a cubie face's half-width a sticker covers (the puzzle cube's make)
STICKER_RAISE = 0.0004  # m a sticker's surface stands above its cubie's face


@dataclass(frozen=True)
class CubeGeometry:
    """Sticker positions of a cube of `edge` metres."""

    edge: float = pc.EDGE

    @property
    def pitch(self) -> float:
        return self.edge / 3

    @property
    def sticker_half(self) -> float:
        """Half the side of a sticker (m)."""
        return (self.pitch / 2 - pc.GAP / 2) * STICKER_FRACTION

    @property
    def face_offset(self) -> float:
        """Distance (m) from the cube's centre to the plane of a face's stickers."""
        return self.pitch + self.pitch / 2 - pc.GAP / 2 + STICKER_RAISE

    @cached_property
    def stickers(self) -> dict[str, list[tuple[int, np.ndarray]]]:
        """Per face: (facelet index, grid position) of its nine stickers."""
        out: dict[str, list[tuple[int, np.ndarray]]] = {}
        for face in FACES:
            axis = np.array(pc.AXES[face])
            cells = []
            for cell in itertools.product((-1, 0, 1), repeat=3):
                p = np.array(cell)
                if p @ axis == 1:
                    cells.append((pc.facelet_index(face, p), p))
            out[face] = sorted(cells, key=lambda c: c[0])
        return out

    def centre(self, position: np.ndarray, face: str) -> np.ndarray:
        """A sticker's centre (cube frame) at grid `position` on `face`."""
        axis = np.array(pc.AXES[face], float)
        return position * self.pitch + axis * (self.face_offset - self.pitch)

    def outline(self, position: np.ndarray, face: str, scale: float = 1.0) -> np.ndarray:
        """(4, 3) corners of a sticker (cube frame), shrunk by `scale` about its centre."""
        column, row = (np.array(a, float) for a in pc._READING[face])
        s = self.sticker_half * scale
        c = self.centre(position, face)
        return np.array(
            [c - s * column - s * row, c + s * column - s * row, c + s * column + s * row, c - s * column + s * row]
        )


def face_axes(face: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(column, row, outward normal) of a face in the cube frame."""
    column, row = (np.array(a, float) for a in pc._READING[face])
    return column, row, np.array(pc.AXES[face], float)


def cube_symmetries() -> tuple[np.ndarray, ...]:
    """The 24 rotations under which a cube looks the same geometrically."""
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            m = np.zeros((3, 3))
            for row, (col, sign) in enumerate(zip(perm, signs)):
                m[row, col] = sign
            if np.linalg.det(m) > 0:
                out.append(m)
    return tuple(out)


def nearest_to_world(rotation: np.ndarray) -> np.ndarray:
    """Of the 24 rotations equivalent to `rotation` under the cube's symmetry, the one closest to
    the world axes: a geometric fit cannot tell which face is U, the cube standing U up can."""
    return max((rotation @ s for s in cube_symmetries()), key=lambda r: float(np.trace(r)))
