"""Input checks shared by the simulation API: every bad input is a ValueError
that names what was wrong, so a caller (or an agent's shell) can report it."""

from __future__ import annotations

import math

import numpy as np


def vector(value, length: int, what: str) -> np.ndarray:
    """A finite float vector of exactly ``length`` entries."""
    arr = np.array(value, dtype=float)  # a copy, never the caller's array
    if arr.shape != (length,):
        raise ValueError(f"{what}: expected a vector of length {length}, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{what}: contains NaN or infinite entries: {arr}")
    return arr


def floats(value, length: int, what: str) -> list[float]:
    """`vector` as a list of floats, at once for what most callers give (a list of ``length``
    finite floats: an order decoded from a message, every period); anything else goes through
    `vector`, with its errors."""
    if type(value) is list and len(value) == length and all(type(v) is float and math.isfinite(v) for v in value):
        return list(value)
    return vector(value, length, what).tolist()


def pose(value, what: str) -> np.ndarray:
    """A finite 4×4 homogeneous transform with an orthonormal, right-handed rotation."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (4, 4):
        raise ValueError(f"{what}: expected a 4x4 pose, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what}: contains NaN or infinite entries")
    rot = arr[:3, :3]
    if (
        not np.allclose(rot.T @ rot, np.eye(3), atol=1e-6)
        or np.linalg.det(rot) < 0
        or not np.allclose(arr[3], [0, 0, 0, 1])
    ):
        raise ValueError(f"{what}: not a rigid transform (rotation must be orthonormal, last row 0 0 0 1)")
    return arr.copy()


def positive(value: float, what: str) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"{what}: must be a positive finite number, got {value}")
    return value
