"""Sticker colours: sampled in CIELAB, clustered into six classes of nine anchored on the centres.

Each sticker's colour is the median of the pixels inside its outline
(projected from the estimated pose, shrunk to keep clear of the plastic
border). Faces turned differently to the lights differ in brightness by
a factor (a red sticker on a face in shade has the lightness of an orange
one in light), so the colour is first scaled to unit brightness (its
largest channel to 1: the renderer's image is linear in the light) and
then converted to CIELAB, where distance follows perceived colour
difference. The six centres seed
the six classes; a balanced assignment (every class exactly nine stickers,
each centre in its own class; `scipy.optimize.linear_sum_assignment`)
alternates with re-estimating each class's mean until it settles. A
sticker's confidence is its margin: the distance to the nearest other
class's mean minus the distance to its own (negative when the balance
forced it away from the class it looks most like).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment

SAMPLE_SCALE = 0.6  # of a sticker's side sampled, about its centre
MAX_ROUNDS = 10
CENTRES = tuple(9 * k + 4 for k in range(6))


@dataclass(frozen=True)
class Classification:
    """Class 0..5 (the face whose centre anchors it) and margin (ΔE) of each of 54 stickers."""

    classes: np.ndarray
    margins: np.ndarray
    means: np.ndarray  # (6, 3) the classes' mean colours (Lab)


def sticker_lab(image: np.ndarray, outline: np.ndarray) -> np.ndarray:
    """CIELAB of the median colour inside `outline` ((4, 2) pixels), scaled to unit brightness."""
    mask = np.zeros(image.shape[:2], np.uint8)
    cv2.fillConvexPoly(mask, np.round(outline).astype(np.int32), 1)
    pixels = image[mask.astype(bool)]
    if len(pixels) == 0:
        raise ValueError("a sticker's outline covers no pixel")
    rgb = np.median(pixels, axis=0).astype(np.float32)
    rgb = (rgb / max(float(rgb.max()), 1.0)).reshape(1, 1, 3)
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2Lab).ravel().astype(float)


def classify(lab: np.ndarray) -> Classification:
    """Six balanced classes of the (54, 3) sticker colours, anchored on the centres."""
    colours = lab
    means = colours[list(CENTRES)]
    classes = None
    for _ in range(MAX_ROUNDS):
        new = _balanced(colours, means)
        if classes is not None and np.array_equal(new, classes):
            break
        classes = new
        means = np.array([colours[classes == k].mean(axis=0) for k in range(6)])
    assert classes is not None  # MAX_ROUNDS ≥ 1
    distances = np.linalg.norm(colours[:, None, :] - means[None, :, :], axis=2)
    own = distances[np.arange(54), classes]
    others = np.where(np.eye(6, dtype=bool)[classes], np.inf, distances).min(axis=1)
    return Classification(classes, others - own, means)


def _balanced(colours: np.ndarray, means: np.ndarray) -> np.ndarray:
    """Each sticker's class, nine per class, centres fixed, least total distance."""
    distances = np.linalg.norm(colours[:, None, :] - means[None, :, :], axis=2)
    for k, centre in enumerate(CENTRES):
        pinned = np.full(6, 1e6)
        pinned[k] = 0.0
        distances[centre] = pinned
    rows, slots = linear_sum_assignment(np.repeat(distances, 9, axis=1))
    classes = np.empty(54, int)
    classes[rows] = slots // 9
    return classes
