"""The cube's pose from the faces seen: PnP on each face's sticker corners, fused over views.

Each detected face gives 36 sticker corners whose places on the face are
known from the cube's make; `cv2.solvePnP` (IPPE for a plane, then
Levenberg–Marquardt) gives that face's pose in the camera, and the cube's
centre lies `face_offset` behind it. A fit cannot tell the cube's faces
apart (its 24 symmetries), so each estimate is taken as the equivalent
rotation nearest the world axes — the cube stands U up on the stand, which
is what names its faces — and the views' estimates are averaged.
"""

from __future__ import annotations

import cv2
import numpy as np

from .camera import PinholeCamera
from .geometry import CubeGeometry, cube_symmetries, nearest_to_world
from .stickers import FaceDetection

_SIGNS = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1)], float)


def face_model_points(geometry: CubeGeometry) -> np.ndarray:
    """(3, 3, 4, 3) sticker corners in a face's own frame (x along columns, y along rows, z out)."""
    pitch, half = geometry.pitch, geometry.sticker_half
    points = np.zeros((3, 3, 4, 3))
    for r in range(3):
        for c in range(3):
            points[r, c, :, :2] = np.array([(c - 1) * pitch, (r - 1) * pitch]) + half * _SIGNS
    return points


def pose_from_face(detection: FaceDetection, camera: PinholeCamera, geometry: CubeGeometry) -> np.ndarray | None:
    """^wT_o of the cube (rotation nearest the world axes) from one face, or None if PnP fails."""
    objects = face_model_points(geometry).reshape(-1, 3)
    pixels = detection.corners.reshape(-1, 2)
    ok, rvec, tvec = cv2.solvePnP(objects, pixels, camera.matrix, None, flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        return None
    rvec, tvec = cv2.solvePnPRefineLM(objects, pixels, camera.matrix, None, rvec, tvec)
    rotation = cv2.Rodrigues(rvec)[0]
    t = tvec.ravel()
    normal = rotation[:, 2] if rotation[:, 2] @ -t > 0 else -rotation[:, 2]   # out of the face, toward the camera
    pose = np.eye(4)
    pose[:3, :3] = nearest_to_world(camera.pose[:3, :3] @ rotation)
    pose[:3, 3] = camera.pose[:3, :3] @ (t - normal * geometry.face_offset) + camera.pose[:3, 3]
    return pose


def fuse(poses: list[np.ndarray]) -> np.ndarray:
    """The mean pose: mean position, the rotation nearest the mean matrix (SVD)."""
    u, _, vt = np.linalg.svd(np.mean([p[:3, :3] for p in poses], axis=0))
    rotation = u @ np.diag([1, 1, np.linalg.det(u @ vt)]) @ vt
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = np.mean([p[:3, 3] for p in poses], axis=0)
    return pose


def pose_error(estimate: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """(mm, degrees) between two cube poses, the angle up to the cube's symmetry."""
    distance = float(np.linalg.norm(estimate[:3, 3] - truth[:3, 3])) * 1000
    angles = []
    for s in cube_symmetries():
        relative = (estimate[:3, :3] @ s).T @ truth[:3, :3]
        angles.append(np.degrees(np.arccos(np.clip((np.trace(relative) - 1) / 2, -1, 1))))
    return distance, float(min(angles))
