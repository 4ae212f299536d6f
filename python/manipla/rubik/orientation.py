"""The cube frame F_o, its 24 orientations in the world, and face turns as rotations.

Cube-frame axes follow the solver's faces: +x is R, +y is B, +z is U (so
−x is L, −y is F, −z is D), a right-handed frame seen from the front. A
face turn is a rotation of that face's layer about its outward normal by
−90° per quarter (clockwise seen from outside), as in the seed's
Rot(u, φ), u ∈ {x_o, y_o, z_o}, φ ∈ {±π/2, π}.

A held cube's orientation is a rotation matrix R = ^wR_o with integer
entries; face ``f`` then points along ``R @ NORMALS[f]`` in the world.
The solver always names faces in the cube frame (its centres), so tracking
R is all the orientation tracking there is: a turn of face f is a turn of
whichever physical layer f now faces.
"""

from __future__ import annotations

import itertools

import numpy as np

FACES = "URFDLB"
NORMALS = {
    "U": np.array([0, 0, 1]),
    "R": np.array([1, 0, 0]),
    "F": np.array([0, -1, 0]),
    "D": np.array([0, 0, -1]),
    "L": np.array([-1, 0, 0]),
    "B": np.array([0, 1, 0]),
}
OPPOSITE = {"U": "D", "D": "U", "R": "L", "L": "R", "F": "B", "B": "F"}


def _rotations() -> list[np.ndarray]:
    """The 24 proper rotations with integer entries, identity first."""
    found = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            R = np.zeros((3, 3), dtype=int)
            for row, (col, sign) in enumerate(zip(perm, signs)):
                R[row, col] = sign
            if round(np.linalg.det(R)) == 1:
                found.append(R)
    found.sort(key=lambda R: (not np.array_equal(R, np.eye(3, dtype=int)), R.tobytes()))
    return found


ROTATIONS: list[np.ndarray] = _rotations()
_INDEX = {R.tobytes(): i for i, R in enumerate(ROTATIONS)}


def rotation_index(R: np.ndarray) -> int:
    """Index into ROTATIONS of an integer rotation (KeyError if not one)."""
    return _INDEX[np.rint(R).astype(int).tobytes()]


def quarter_rotation(axis: np.ndarray, quarters: int) -> np.ndarray:
    """Integer rotation by quarters·90° about a signed unit axis (x, y or z)."""
    axis = np.asarray(axis)
    c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][quarters % 4]
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return (np.eye(3, dtype=int) + s * K + (1 - c) * (K @ K)).astype(int)


def face_towards(R: np.ndarray, world_direction: np.ndarray) -> str:
    """The cube face whose outward normal points along a world axis direction."""
    local = np.rint(np.asarray(R).T @ world_direction).astype(int)
    for face, n in NORMALS.items():
        if np.array_equal(n, local):
            return face
    raise ValueError(f"{world_direction} is not a world axis direction")


def turn_quarters(power: int) -> int:
    """Signed quarter turns about the outward normal for a move power 1, 2, 3
    (R, R2, R'): clockwise is −1; a half turn is taken as −2."""
    return {1: -1, 2: -2, 3: 1}[power]


def parse_move(token: str) -> tuple[str, int]:
    """'R' → ('R', 1), 'R2' → ('R', 2), "R'" → ('R', 3)."""
    if not token or token[0] not in FACES or token[1:] not in ("", "2", "'"):
        raise ValueError(f"not a face turn: {token!r}")
    return token[0], {"": 1, "2": 2, "'": 3}[token[1:]]


def _sticker_geometry() -> tuple[np.ndarray, np.ndarray]:
    """Position and outward normal (cube frame, unit cubie grid) of each of the
    54 facelets in the solver's order: U, R, F, D, L, B, each read row by row
    as seen from outside with the standard net orientation."""
    layout = {  # face: (row -> coordinate, col -> coordinate) as (axis, sign, offset) pairs
        "U": (lambda r, c: (c - 1, 1 - r, 1)),
        "R": (lambda r, c: (1, c - 1, 1 - r)),
        "F": (lambda r, c: (c - 1, -1, 1 - r)),
        "D": (lambda r, c: (c - 1, r - 1, -1)),
        "L": (lambda r, c: (-1, 1 - c, 1 - r)),
        "B": (lambda r, c: (1 - c, 1, 1 - r)),
    }
    pos, nor = [], []
    for face in FACES:
        for r in range(3):
            for c in range(3):
                pos.append(layout[face](r, c))
                nor.append(NORMALS[face])
    return np.array(pos), np.array(nor)


_POSITIONS, _STICKER_NORMALS = _sticker_geometry()


def rotate_facelets(facelets: str, R: np.ndarray) -> str:
    """The facelet string of the same cube after a whole-cube rotation R."""
    moved = {(tuple(R @ p), tuple(R @ n)): i for i, (p, n) in enumerate(zip(_POSITIONS, _STICKER_NORMALS))}
    return "".join(facelets[moved[(tuple(p), tuple(n))]] for p, n in zip(_POSITIONS, _STICKER_NORMALS))


def face_after(R: np.ndarray, face: str) -> str:
    """The face that `face` becomes after the whole cube turns by R."""
    n = R @ NORMALS[face]
    return next(f for f, m in NORMALS.items() if np.array_equal(m, n))
