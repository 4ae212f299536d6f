"""The cube's pose from the faces seen: PnP on each face's sticker corners, fused over views.

Each detected face gives 36 sticker corners whose places on the face are
known from the cube's make; `cv2.solvePnP` (IPPE for a plane, then
Levenberg–Marquardt) gives that face's pose in the camera, and the cube's
centre lies `face_offset` behind it. A fit cannot tell the cube's faces
apart (its 24 symmetries), so each estimate is taken as the equivalent
rotation nearest the world axes — the cube stands U up on the stand, which
is what names its faces — and the views' estimates are averaged, then
refined together: one pose that reprojects every view's corners best.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.optimize import least_squares

from .camera import PinholeCamera
from .geometry import CubeGeometry, cube_symmetries, nearest_to_world
from .stickers import FaceDetection

ROBUST_PX = 1.0  # reprojection error (px) beyond which a corner counts less and less (a misfit quad)
REFINE_ROUNDS = 3
MAX_RESIDUAL_PX = 4.0  # a sticker whose corners reproject worse than this is dropped from a view's fit
MIN_FIT_STICKERS = 5  # a view's fit needs this many stickers left
FUSE_AGREEMENT_DEG = 3.0  # views within this of the medoid are averaged
_SIGNS = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1)], float)


def face_model_points(cell: tuple[int, int], geometry: CubeGeometry) -> np.ndarray:
    """(4, 3) corners of the sticker at grid `cell` (row, column) in a face's own frame
    (x along columns, y along rows, on the plane z = 0)."""
    row, column = cell
    points = np.zeros((4, 3))
    points[:, :2] = np.array([column * geometry.pitch, row * geometry.pitch]) + geometry.sticker_half * _SIGNS
    return points


@dataclass(frozen=True)
class FacePose:
    """One view's estimate: the cube's ^wT_o (rotation nearest the world axes), and the sticker
    corners it was fitted to, as pixels and as the world points the fit puts them at."""

    cube: np.ndarray
    camera: PinholeCamera
    pixels: np.ndarray
    points: np.ndarray


def pose_from_face(detection: FaceDetection, camera: PinholeCamera, geometry: CubeGeometry) -> FacePose | None:
    """The cube's pose from one face's stickers, or None if PnP fails."""
    cells = sorted(detection.corners)
    fit = _fit(cells, detection, camera, geometry)
    if fit is None:
        return None
    # A misfit quad (or a sticker put in the wrong cell) pulls the fit: drop the stickers that
    # reproject worst, fit again, and give up on the view if it still fits badly.
    residual = fit[3].reshape(-1, 4).max(axis=1)
    cells = [cell for cell, r in zip(cells, residual) if r <= MAX_RESIDUAL_PX]
    if len(cells) < len(residual):
        fit = _fit(cells, detection, camera, geometry) if len(cells) >= MIN_FIT_STICKERS else None
        if fit is None or fit[3].max() > MAX_RESIDUAL_PX:
            return None
    rotation, t, objects, _ = fit
    pixels = np.concatenate([detection.corners[cell] for cell in cells])
    normal = rotation[:, 2] if rotation[:, 2] @ -t > 0 else -rotation[:, 2]  # out of the face, toward the camera
    pose = np.eye(4)
    pose[:3, :3] = nearest_to_world(camera.pose[:3, :3] @ rotation)
    pose[:3, 3] = camera.pose[:3, :3] @ (t - normal * geometry.face_offset) + camera.pose[:3, 3]
    in_camera = objects @ rotation.T + t
    points = in_camera @ camera.pose[:3, :3].T + camera.pose[:3, 3]
    return FacePose(pose, camera, pixels, points)


def _fit(cells: list[tuple[int, int]], detection: FaceDetection, camera: PinholeCamera, geometry: CubeGeometry):
    """(R, t, model points, per-corner reprojection error) of a face-frame PnP fit, or None."""
    objects = np.concatenate([face_model_points(cell, geometry) for cell in cells])
    pixels = np.concatenate([detection.corners[cell] for cell in cells])
    ok, rvec, tvec = cv2.solvePnP(objects, pixels, camera.matrix, None, flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        return None
    rvec, tvec = cv2.solvePnPRefineLM(objects, pixels, camera.matrix, None, rvec, tvec)
    projected, _ = cv2.projectPoints(objects, rvec, tvec, camera.matrix, None)
    error = np.linalg.norm(projected.reshape(-1, 2) - pixels, axis=1)
    return cv2.Rodrigues(rvec)[0], tvec.ravel(), objects, error


def fuse(poses: list[np.ndarray]) -> np.ndarray:
    """The mean of the poses that agree with their medoid (the one nearest all others, in
    rotation) within FUSE_AGREEMENT_DEG: mean position, the rotation nearest the mean matrix."""
    angles = np.array([[_angle(a[:3, :3], b[:3, :3]) for b in poses] for a in poses])
    medoid = int(np.argmin(angles.sum(axis=1)))
    agreeing = [p for p, angle in zip(poses, angles[medoid]) if angle <= FUSE_AGREEMENT_DEG]
    u, _, vt = np.linalg.svd(np.mean([p[:3, :3] for p in agreeing], axis=0))
    rotation = u @ np.diag([1, 1, np.linalg.det(u @ vt)]) @ vt
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = np.mean([p[:3, 3] for p in agreeing], axis=0)
    return pose


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    """Degrees of the rotation between two rotation matrices."""
    return float(np.degrees(np.arccos(np.clip((np.trace(a.T @ b) - 1) / 2, -1, 1))))


def refine(faces: list[FacePose], initial: np.ndarray, geometry: CubeGeometry) -> np.ndarray:
    """The one cube pose that best reprojects every view's sticker corners (robust least squares).

    A single view's plane fit is weak in tilt (and a misfit quad can tilt it by degrees); the
    views together, facing six ways, are not. The corners are matched again after each round,
    from the better pose."""
    pose = initial
    for _ in range(REFINE_ROUNDS):
        pose = _refine_once(faces, pose, geometry)
    return pose


def _refine_once(faces: list[FacePose], initial: np.ndarray, geometry: CubeGeometry) -> np.ndarray:
    """Each view's corners matched to the cube's own sticker corners through `initial` (the
    nearest, if within half a sticker), then the pose that reprojects them best."""
    corners = _all_corners(geometry)
    rotation0, origin0 = initial[:3, :3], initial[:3, 3]
    matched = []
    for face in faces:
        local = (face.points - origin0) @ rotation0
        distance = np.linalg.norm(local[:, None, :] - corners[None, :, :], axis=2)
        nearest = distance.argmin(axis=1)
        keep = distance[np.arange(len(local)), nearest] < geometry.sticker_half / 2
        matched.append((face.camera, corners[nearest[keep]], face.pixels[keep]))

    def residuals(x: np.ndarray) -> np.ndarray:
        rotation = rotation0 @ cv2.Rodrigues(x[:3])[0]
        return np.concatenate(
            [
                (camera.project(model @ rotation.T + origin0 + x[3:]) - pixels).ravel()
                for camera, model, pixels in matched
            ]
        )

    solution = least_squares(residuals, np.zeros(6), loss="soft_l1", f_scale=ROBUST_PX)
    pose = np.eye(4)
    pose[:3, :3] = rotation0 @ cv2.Rodrigues(solution.x[:3])[0]
    pose[:3, 3] = origin0 + solution.x[3:]
    return pose


def _all_corners(geometry: CubeGeometry) -> np.ndarray:
    """(216, 3) every sticker's corners in the cube frame."""
    return np.concatenate(
        [geometry.outline(position, face) for face, cells in geometry.stickers.items() for _, position in cells]
    )


def pose_error(estimate: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """(mm, degrees) between two cube poses, the angle up to the cube's symmetry."""
    distance = float(np.linalg.norm(estimate[:3, 3] - truth[:3, 3])) * 1000
    return distance, min(_angle(estimate[:3, :3] @ s, truth[:3, :3]) for s in cube_symmetries())
