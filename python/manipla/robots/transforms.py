"""Homogeneous transforms and the pose error used by every closure constraint.

Poses are 4×4 numpy arrays. The rotation error is the vector
2·vee(M − Mᵀ)/(1 + tr M) with M = R_aᵀ R_b: it equals 2·tan(θ/2)·axis, is
smooth, and has its only zero at M = I (never raw Euler-angle differences).
"""

from __future__ import annotations

import numpy as np


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw)·Ry(pitch)·Rx(roll), the URDF convention."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def pose(xyz=(0.0, 0.0, 0.0), rotation=None) -> np.ndarray:
    """A 4×4 transform from a translation and a 3×3 rotation (default I)."""
    T = np.eye(4)
    T[:3, 3] = np.asarray(xyz, dtype=float)
    if rotation is not None:
        T[:3, :3] = np.asarray(rotation, dtype=float)
    return T


def inverse(T: np.ndarray) -> np.ndarray:
    R, p = T[:3, :3], T[:3, 3]
    Ti = np.eye(4)
    Ti[:3, :3] = R.T
    Ti[:3, 3] = -R.T @ p
    return Ti


def rotation_error(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    """2·tan(θ/2)·axis of the rotation taking Ra to Rb (in Ra's frame)."""
    M = Ra.T @ Rb
    v = np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
    return 2.0 * v / (1.0 + np.trace(M))


def pose_error(Ta: np.ndarray, Tb: np.ndarray) -> np.ndarray:
    """[p_b − p_a ; rotation_error(R_a, R_b)]: zero exactly when Ta = Tb."""
    return np.concatenate([Tb[:3, 3] - Ta[:3, 3], rotation_error(Ta[:3, :3], Tb[:3, :3])])


def slerp(Ra: np.ndarray, Rb: np.ndarray, t: float) -> np.ndarray:
    """Rotation a fraction t of the way from Ra to Rb along the geodesic."""
    M = Ra.T @ Rb
    angle = np.arccos(np.clip((np.trace(M) - 1.0) / 2.0, -1.0, 1.0))
    if angle < 1e-12:
        return Ra.copy()
    axis = np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
    axis /= np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    a = t * angle
    return Ra @ (np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K)


def interpolate_pose(Ta: np.ndarray, Tb: np.ndarray, t: float) -> np.ndarray:
    """Straight line in position, geodesic in rotation."""
    return pose((1 - t) * Ta[:3, 3] + t * Tb[:3, 3], slerp(Ta[:3, :3], Tb[:3, :3], t))


def pose_interpolator(Ta: np.ndarray, Tb: np.ndarray):
    """t ↦ interpolate_pose(Ta, Tb, t), the geodesic's axis and angle computed once (the same poses)."""
    Ra, pa, pb = Ta[:3, :3].copy(), Ta[:3, 3].copy(), Tb[:3, 3].copy()
    M = Ra.T @ Tb[:3, :3]
    angle = np.arccos(np.clip((np.trace(M) - 1.0) / 2.0, -1.0, 1.0))
    if angle < 1e-12:
        return lambda t: pose((1 - t) * pa + t * pb, Ra.copy())
    axis = np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
    axis /= np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])

    def at(t: float) -> np.ndarray:
        a = t * angle
        return pose((1 - t) * pa + t * pb, Ra @ (np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K))

    return at
