"""Finding one face of the cube in an image: its stickers as quadrilaterals on a 3×3 grid.

A sticker is a bright or coloured square framed by the cube's black plastic:
a region of the image set apart by darker pixels (below a threshold on each
pixel's brightest channel, or below its neighbourhood's mean). Regions that
are convex quadrilaterals of a plausible size are candidates; the face is a
candidate near the image centre (a view is aimed at the face) and the ones
of similar size around it that sit on the grid its sides span.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

MIN_AREA = 40  # px: smaller holes are noise
THRESHOLD_FRACTIONS = (1.0, 0.6, 0.4, 0.25)  # of Otsu's threshold, tried in turn
LOCAL_WINDOW = 15  # px: the neighbourhood a pixel is compared with
LOCAL_MARGINS = (4, 8)  # grey levels a pixel may lie under its neighbourhood's mean and count as bright
GRID_TOLERANCE = 0.25  # of a grid step: how far a sticker's centre may lie from its grid cell
MIN_STICKERS = 7  # of the nine, for a face to count as found
HUBS_TRIED = 5  # candidates nearest the image centre tried as the face's centre sticker


@dataclass(frozen=True)
class FaceDetection:
    """The stickers found on a face's grid: `corners[(row, col)]` (rows and columns −1..1) is a
    (4, 2) quad in pixels ordered along (−u−v, +u−v, +u+v, −u+v), with u, v the grid's two
    directions in the image. A sticker may be missing (merged with its neighbour over a thin
    plastic line at the cube's edge); the centre one never is."""

    corners: dict[tuple[int, int], np.ndarray]


def _candidates(value: np.ndarray, threshold: float, margin: float) -> list[np.ndarray]:
    """(4, 2) convex quads set apart by the plastic: pixels darker than `threshold`, or more than
    `margin` darker than their neighbourhood (the thin lines between stickers, which blur toward
    them)."""
    local = cv2.blur(value.astype(np.float32), (LOCAL_WINDOW, LOCAL_WINDOW))
    mask = np.where((value > threshold) & (value > local - margin), 255, 0).astype(np.uint8)
    bright = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    contours, _ = cv2.findContours(bright, cv2.RETR_LIST, cv2.CHAIN_APPROX_SIMPLE)
    quads = []
    for contour in contours:
        area = cv2.contourArea(contour)
        if area < MIN_AREA:
            continue
        hull = cv2.convexHull(contour)
        if area < 0.9 * cv2.contourArea(hull):
            continue
        poly = cv2.approxPolyDP(hull, 0.06 * cv2.arcLength(hull, True), True)
        if len(poly) == 4:
            quads.append(_refine(contour, poly.reshape(4, 2).astype(float)))
    return quads


def _refine(contour: np.ndarray, quad: np.ndarray) -> np.ndarray:
    """Corners as intersections of lines fitted to the contour's four sides (sub-pixel)."""
    points = contour.reshape(-1, 2).astype(float)
    lines = []
    for k in range(4):
        a, b = quad[k], quad[(k + 1) % 4]
        direction = (b - a) / np.linalg.norm(b - a)
        normal = np.array([-direction[1], direction[0]])
        along = (points - a) @ direction
        near = (
            (np.abs((points - a) @ normal) < 2.0)
            & (along > 0.15 * np.linalg.norm(b - a))
            & (along < 0.85 * np.linalg.norm(b - a))
        )
        if near.sum() < 2:
            return quad
        vx, vy, x0, y0 = cv2.fitLine(points[near].astype(np.float32), cv2.DIST_L2, 0, 0.01, 0.01).ravel()
        lines.append((np.array([x0, y0]), np.array([vx, vy])))
    corners = []
    for k in range(4):
        (p, d), (q, e) = lines[k - 1], lines[k]
        system = np.column_stack([d, -e])
        if abs(np.linalg.det(system)) < 0.1:  # sides nearly parallel: not a quad after all
            return quad
        s = np.linalg.solve(system, q - p)
        corners.append(p + s[0] * d)
    return np.array(corners)


def detect_face(image: np.ndarray) -> FaceDetection | None:
    """The face nearest the image centre, or None when no 3×3 grid of stickers is found.

    Thresholds are tried in turn until one yields the grid: Otsu's first, then lower ones
    (a bright background draws Otsu's above the darker stickers: a blue face on a lit table in
    dim light), each with a tight and a loose test of darkness against the neighbourhood
    (tight parts stickers over a faint line, loose keeps a noisy sticker in shade whole)."""
    value = cv2.medianBlur(image.max(axis=2), 3)  # sensor noise off, edges kept
    otsu, _ = cv2.threshold(value, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    for fraction in THRESHOLD_FRACTIONS:
        for margin in LOCAL_MARGINS:
            face = _grid(image.shape, _candidates(value, fraction * otsu, margin))
            if face is not None:
                return face
    return None


def _grid(shape: tuple[int, ...], quads: list[np.ndarray]) -> FaceDetection | None:
    """The 3×3 grid of quads around a hub: the candidates nearest the image centre in turn."""
    if len(quads) < 9:
        return None
    centres = np.array([q.mean(axis=0) for q in quads])
    middle = np.array([shape[1], shape[0]]) / 2
    for hub in np.argsort(np.linalg.norm(centres - middle, axis=1))[:HUBS_TRIED]:
        face = _grid_around(quads[hub], quads)
        if face is not None:
            return face
    return None


def _grid_around(hub: np.ndarray, quads: list[np.ndarray]) -> FaceDetection | None:
    """The quads on the grid `hub`'s sides span, with `hub` at its centre, if enough are there."""
    # The grid's directions: the hub's side vectors, one sticker side long each.
    u = (hub[1] - hub[0] + hub[2] - hub[3]) / 2
    v = (hub[3] - hub[0] + hub[2] - hub[1]) / 2
    if abs(u[0] * v[1] - u[1] * v[0]) < MIN_AREA:
        return None
    hub_area = cv2.contourArea(hub.astype(np.float32))
    scale = np.linalg.norm(u) / _grid_step(float(np.linalg.norm(u)), hub, quads)
    cells: dict[tuple[int, int], np.ndarray] = {}
    for quad in quads:
        if not 0.5 < cv2.contourArea(quad.astype(np.float32)) / hub_area < 2.0:
            continue
        uv = np.linalg.solve(np.column_stack([u, v]), quad.mean(axis=0) - hub.mean(axis=0)) * scale
        cell = np.rint(uv)
        if np.all(np.abs(cell) <= 1) and np.all(np.abs(uv - cell) < GRID_TOLERANCE):
            cells.setdefault((int(cell[1]), int(cell[0])), _ordered(quad, u, v))
    if len(cells) < MIN_STICKERS:
        return None
    return FaceDetection(cells)


def _grid_step(side: float, hub: np.ndarray, quads: list[np.ndarray]) -> float:
    """The distance between neighbouring stickers' centres: the hub's nearest neighbour's."""
    centre = hub.mean(axis=0)
    distances = sorted(float(np.linalg.norm(q.mean(axis=0) - centre)) for q in quads)
    near = [d for d in distances if 0.9 * side < d < 2.0 * side]
    return near[0] if near else side


def _ordered(quad: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The quad's corners in the order (−u−v, +u−v, +u+v, −u+v)."""
    offsets = quad - quad.mean(axis=0)
    basis = np.linalg.solve(np.column_stack([u, v]), offsets.T).T
    signs = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
    return np.array([quad[int(np.argmax(basis @ np.array(s)))] for s in signs])
