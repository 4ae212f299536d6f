"""Reading rendered cubes: exact or flagged, never accepted wrong; the pose within 2 mm and 2°."""

import numpy as np
import pytest

from manipla.vision import LIGHTINGS, Status, localize, pose_error, see
from manipla.vision.views import Frame

from .conftest import SEEDS


@pytest.mark.parametrize("lighting", list(LIGHTINGS))
@pytest.mark.parametrize("seed", SEEDS)
def test_a_reading_is_exact_or_flagged(sightings, seed, lighting):
    world, _, result = sightings[seed, lighting]
    truth = world.read_cube().facelets
    assert result.facelets is not None and len(result.confidence) == 54
    if result.accepted:
        assert result.facelets == truth
    else:
        assert result.doubtful, "a reading that is not accepted names the stickers in doubt"
        wrong = {i for i in range(54) if result.facelets[i] != truth[i]}
        assert wrong <= set(result.doubtful) or result.status is Status.INVALID


def test_most_readings_are_accepted(sightings):
    """Flagging everything would be safe and useless."""
    accepted = [r.accepted for _, _, r in sightings.values()]
    assert sum(accepted) >= len(accepted) - 1


@pytest.mark.parametrize("lighting", list(LIGHTINGS))
def test_pose_is_within_2_mm_and_2_degrees(sightings, lighting):
    for seed in SEEDS:
        world, _, result = sightings[seed, lighting]
        millimetres, degrees = pose_error(result.pose, world.cube_pose())
        assert millimetres <= 2.0 and degrees <= 2.0, (seed, millimetres, degrees)


def test_every_face_is_read_from_the_view_aimed_at_it(sightings):
    _, _, result = sightings[SEEDS[0], "bright"]
    assert result.faces_seen == {face: face for face in "URFDLB"}


def test_a_painted_sticker_is_never_accepted(cell, rendering):
    """One sticker painted another face's colour: ten of one colour, eight of another, no legal cube."""
    from manipla.cube import Cube
    from manipla.rubik.execute.world import CellWorld
    from manipla.sim import puzzle_cube as pc

    world = CellWorld.build(cell, Cube.random(SEEDS[0]).facelets)
    model = world.scene.model
    model.geom("cube/cubie_ppp/U").rgba[:3] = pc.COLOURS["B"]
    _, result = see(world, looks=1, noise=0.0)
    assert not result.accepted
    assert result.status in (Status.INVALID, Status.LOW_CONFIDENCE)


def test_frames_without_a_cube_are_not_found(sightings):
    _, frames, _ = sightings[SEEDS[0], "bright"]
    blank = [Frame(f.view, np.full_like(f.image, 90), f.camera) for f in frames]
    result = localize(blank)
    assert result.status is Status.NOT_FOUND and result.facelets is None and not result.accepted


def test_a_doubtful_reading_is_looked_at_again_and_then_reported(cell, rendering):
    """With a margin no reading can meet, every look is doubtful: two looks, then low confidence."""
    from manipla.cube import Cube
    from manipla.rubik.execute.world import CellWorld

    world = CellWorld.build(cell, Cube.random(SEEDS[1]).facelets)
    _, result = see(world, looks=2, min_margin=1e3, noise=6.0)
    assert result.status is Status.LOW_CONFIDENCE and result.looks == 2 and len(result.doubtful) == 54
    assert result.facelets == world.read_cube().facelets  # the reading is kept, flagged, not replaced
