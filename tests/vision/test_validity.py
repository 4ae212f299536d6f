"""The validity check on classified stickers, and the pose metric."""

import itertools

import numpy as np
import pytest

from manipla.cube import Cube
from manipla.vision import Status
from manipla.vision.colours import CENTRES, Classification
from manipla.vision.geometry import cube_symmetries
from manipla.vision.localize import MIN_MARGIN, judge
from manipla.vision.pose import pose_error

FACES = "URFDLB"


def classification(facelets: str, margin: float = 30.0) -> Classification:
    classes = np.array([FACES.index(c) for c in facelets])
    return Classification(classes, np.full(54, margin), np.zeros((6, 3)))


def test_a_correct_confident_reading_is_ok():
    facelets = Cube.random(3).facelets
    result = judge(classification(facelets), np.eye(4), {})
    assert result.status is Status.OK and result.facelets == facelets and result.doubtful == ()


@pytest.mark.parametrize("seed", range(4))
def test_two_swapped_stickers_are_caught(seed):
    facelets = list(Cube.random(seed).facelets)
    rng = np.random.default_rng(seed)
    movable = [i for i in range(54) if i not in CENTRES]
    for _ in range(10):
        i, j = rng.choice(movable, 2, replace=False)
        if facelets[i] == facelets[j]:
            continue
        swapped = facelets.copy()
        swapped[i], swapped[j] = swapped[j], swapped[i]
        result = judge(classification("".join(swapped)), np.eye(4), {})
        assert result.status is Status.INVALID and "not a legal cube" in result.reason
        assert not result.accepted and result.doubtful


def test_a_doubtful_sticker_makes_a_legal_reading_low_confidence():
    facelets = Cube.random(5).facelets
    c = classification(facelets)
    margins = c.margins.copy()
    margins[[7, 30]] = MIN_MARGIN / 2
    result = judge(Classification(c.classes, margins, c.means), np.eye(4), {})
    assert result.status is Status.LOW_CONFIDENCE and result.doubtful == (7, 30) and not result.accepted


def test_pose_error_ignores_the_cubes_symmetry_but_not_a_tilt():
    truth = np.eye(4)
    for symmetry in itertools.islice(cube_symmetries(), 0, 24, 5):
        turned = np.eye(4)
        turned[:3, :3] = symmetry
        assert pose_error(turned, truth) == pytest.approx((0.0, 0.0), abs=1e-6)
    tilted = np.eye(4)
    a = np.radians(3.0)
    tilted[:3, :3] = [[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]]
    tilted[:3, 3] = [0.001, 0, 0]
    assert pose_error(tilted, truth) == pytest.approx((1.0, 3.0), abs=1e-6)
