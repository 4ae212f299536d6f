import numpy as np
import pytest
from hypothesis import given, strategies as st

from manipla.cube import Cube
from manipla.rubik.orientation import (
    NORMALS,
    ROTATIONS,
    face_after,
    face_towards,
    parse_move,
    quarter_rotation,
    rotate_facelets,
    rotation_index,
)

MOVES = [f + p for f in "URFDLB" for p in ("", "2", "'")]


def test_the_24_rotations_are_distinct_proper_and_closed():
    assert len({R.tobytes() for R in ROTATIONS}) == 24
    for R in ROTATIONS:
        assert np.array_equal(R.T @ R, np.eye(3)) and round(np.linalg.det(R)) == 1
    for A in ROTATIONS[:6]:
        for B in ROTATIONS:
            rotation_index(A @ B)  # raises if the product left the group


@given(st.integers(0, 23), st.sampled_from(MOVES), st.integers(0, 10_000))
def test_a_move_on_a_rotated_cube_turns_the_layer_its_face_now_faces(r, move, seed):
    """Orientation tracking against the cube model: turning face f of the cube
    and then rotating it equals rotating it and turning whichever face f went to."""
    R = ROTATIONS[r]
    cube = Cube.random(seed)
    lhs = rotate_facelets(cube.apply(move).facelets, R)
    rhs = Cube.from_facelets(rotate_facelets(cube.facelets, R)).apply(face_after(R, move[0]) + move[1:])
    assert lhs == rhs.coloured_facelets


@given(st.integers(0, 23))
def test_face_towards_inverts_the_world_direction_of_a_face(r):
    R = ROTATIONS[r]
    for face, n in NORMALS.items():
        assert face_towards(R, R @ n) == face


def test_quarter_rotations_compose_to_a_full_turn_and_follow_the_right_hand():
    z = np.array([0, 0, 1])
    assert np.array_equal(np.linalg.matrix_power(quarter_rotation(z, 1), 4), np.eye(3))
    assert np.array_equal(quarter_rotation(z, 1) @ [1, 0, 0], [0, 1, 0])


@pytest.mark.parametrize("bad", ["", "X", "R3", "r", "R''", "U 2"])
def test_bad_move_tokens_are_rejected(bad):
    with pytest.raises(ValueError, match="not a face turn"):
        parse_move(bad)
