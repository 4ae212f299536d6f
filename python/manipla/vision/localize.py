"""Localize: the cube's pose and state from camera frames alone.

Every frame's face is found and, if its stickers fit a plane pose well,
gives a pose; the fused pose says which face each frame that found one
sees and where its stickers are; their colours are
classified together; the reading must be a legal cube (the cube model's
own validation) with every sticker's margin above `min_margin`, or it is
reported as doubtful or invalid, with the stickers in question.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..cube import Cube, CubeError
from .colours import SAMPLE_SCALE, Classification, classify, sticker_lab
from .geometry import FACES, CubeGeometry, face_axes
from .pose import fuse, pose_from_face, refine
from .result import LocalizeResult, Status
from .stickers import detect_face
from .views import Frame

MIN_MARGIN = 6.0  # ΔE (Lab, at unit brightness) a sticker's colour must be nearer its class than any other


def localize(
    frames: Sequence[Frame], geometry: CubeGeometry = CubeGeometry(), min_margin: float = MIN_MARGIN
) -> LocalizeResult:
    """Find the cube in `frames` (calibrated views that together show all six faces) and read it."""
    found, poses = [], []
    for frame in frames:
        detection = detect_face(frame.image)
        if detection is not None:
            found.append(frame)
            face_pose = pose_from_face(detection, frame.camera, geometry)
            if face_pose is not None:
                poses.append(face_pose)
    if not poses:
        return _failed(Status.NOT_FOUND, "no view shows a face of the cube", None, {})
    pose = refine(poses, fuse([p.cube for p in poses]), geometry)
    seen = _faces_seen(found, pose)
    missing = [face for face in FACES if face not in seen]
    if missing:
        return _failed(Status.NOT_FOUND, f"face(s) {''.join(missing)} not found in any view", pose, seen)
    frame_of = {f.view: f for f in frames}
    lab = np.zeros((54, 3))
    for face, view in seen.items():
        frame = frame_of[view]
        for index, position in geometry.stickers[face]:
            outline = frame.camera.project(_to_world(pose, geometry.outline(position, face, SAMPLE_SCALE)))
            lab[index] = sticker_lab(frame.image, outline)
    return judge(classify(lab), pose, seen, min_margin)


def judge(
    classification: Classification, pose: np.ndarray | None, seen: dict[str, str], min_margin: float = MIN_MARGIN
) -> LocalizeResult:
    """The result of a classification: invalid, doubtful or OK (the validity check)."""
    facelets = "".join(FACES[k] for k in classification.classes)
    confidence = tuple(float(m) for m in classification.margins)
    doubtful = tuple(int(i) for i in np.flatnonzero(classification.margins < min_margin))
    try:
        Cube.from_facelets(facelets)
    except CubeError as exc:
        weakest = tuple(int(i) for i in np.argsort(classification.margins)[:4])
        return LocalizeResult(
            Status.INVALID, f"not a legal cube: {exc}", facelets, confidence, doubtful or weakest, pose, seen
        )
    if doubtful:
        return LocalizeResult(
            Status.LOW_CONFIDENCE,
            f"{len(doubtful)} sticker(s) below a margin of {min_margin:g}: {', '.join(map(str, doubtful))}",
            facelets,
            confidence,
            doubtful,
            pose,
            seen,
        )
    return LocalizeResult(Status.OK, "", facelets, confidence, (), pose, seen)


def _faces_seen(frames: Sequence[Frame], pose: np.ndarray) -> dict[str, str]:
    """Each face and the view that sees it most squarely (the face turned most toward its camera)."""
    best: dict[str, tuple[float, str]] = {}
    for frame in frames:
        toward = frame.camera.position - pose[:3, 3]
        toward /= np.linalg.norm(toward)
        facing = {face: float((pose[:3, :3] @ face_axes(face)[2]) @ toward) for face in FACES}
        face = max(facing, key=facing.__getitem__)
        if face not in best or facing[face] > best[face][0]:
            best[face] = (facing[face], frame.view)
    return {face: view for face, (_, view) in sorted(best.items(), key=lambda kv: FACES.index(kv[0]))}


def _to_world(pose: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ pose[:3, :3].T + pose[:3, 3]


def _failed(status: Status, reason: str, pose: np.ndarray | None, seen: dict[str, str]) -> LocalizeResult:
    return LocalizeResult(status, reason, None, (), (), pose, seen)
