"""The physical cube: layers that turn by contact, a detent, and a reader of its state.

The reader is checked against the cube engine (a separate implementation:
Rust, facelets from cubie permutations), never against itself.
"""

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from manipla.cube import Cube
from manipla.sim import puzzle_cube as pc

from .cube_rig import QUARTER, fixed_cube, settle, turn

SOLVED = Cube.from_moves("").facelets


@pytest.fixture(scope="module")
def rig():
    return fixed_cube()


def test_a_new_cube_rests_solved_and_aligned(rig):
    model, data, cube = rig
    reading = pc.read_state(model, data, cube)
    assert reading.facelets == SOLVED and reading.aligned and not reading.misaligned_layers
    assert len(cube.cubies) == 26 and abs(cube.edge - 0.057) < 1e-12


def test_a_scramble_turned_by_contact_reads_as_the_cube_engine_says():
    model, data, cube = fixed_cube()
    moves = ["U", "R'", "F2", "D", "L'", "B"]
    for i, move in enumerate(moves):
        achieved = turn(model, data, cube, move[0], QUARTER[move[1:]])
        assert abs(achieved - QUARTER[move[1:]]) < np.radians(5), f"{move}: turned {np.degrees(achieved):.1f}°"
        reading = pc.read_state(model, data, cube)
        assert reading.facelets == Cube.from_moves(" ".join(moves[: i + 1])).facelets, f"after {moves[: i + 1]}"
        assert reading.aligned, f"after {move}: a cubie is {reading.worst_cubie_deg:.1f}° off"


def twist_layer(model, data, cube, face: str, degrees: float) -> None:
    pc.set_layer_turned(model, data, cube, face, np.radians(degrees))
    mujoco.mj_forward(model, data)


def test_setting_layers_turned_reads_as_the_moves_they_make():
    model, data, cube = fixed_cube()
    moves = ["R", "U'", "F2", "B", "L2", "D'"]
    for move in moves:
        pc.set_layer_turned(model, data, cube, move[0], QUARTER[move[1:]])
    assert pc.read_state(model, data, cube).facelets == Cube.from_moves(" ".join(moves)).facelets


def test_a_layer_fifteen_degrees_off_is_flagged_and_the_detent_pulls_it_back():
    model, data, cube = fixed_cube()
    twist_layer(model, data, cube, "R", 15)
    reading = pc.read_state(model, data, cube)
    assert reading.misaligned_layers == ["R"] and not reading.aligned
    assert abs(reading.layer_deg["R"] - 15) < 1.0
    assert reading.facelets == SOLVED  # nearest quarter position: still solved
    settle(model, data, cube, 1.0)
    reading = pc.read_state(model, data, cube)
    assert reading.aligned and reading.facelets == SOLVED


def test_only_an_aligned_layer_turns():
    model, data, cube = fixed_cube()
    twist_layer(model, data, cube, "U", 45)  # U half-way: R would have to carry U's cubies with it
    before = pc.read_state(model, data, cube)
    r_layer = [c for c in cube.cubies if c.home[0] == 1]  # the R layer's cubies as they were
    achieved = turn(model, data, cube, "R", -np.pi / 2, members=r_layer)
    assert abs(achieved) < np.radians(10), f"R turned {np.degrees(achieved):.1f}° through a misaligned U"
    assert before.misaligned_layers == ["U"]


def test_the_reader_names_every_facelet_once():
    indices = sorted(
        pc.facelet_index(face, position)
        for face, axis in pc.AXES.items()
        for position in [p for p in np.ndindex(3, 3, 3)]
        if (np.asarray(position) - 1) @ np.asarray(axis) == 1
        for position in [np.asarray(position) - 1]
    )
    assert indices == list(range(54))


rotations = (
    st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1))
    .filter(lambda q: np.linalg.norm(q) > 0.1)
    .map(lambda q: np.asarray(q) / np.linalg.norm(q))
)


def matrix(quat) -> np.ndarray:
    out = np.zeros(9)
    mujoco.mju_quat2Mat(out, np.asarray(quat, float))
    return out.reshape(3, 3)


@given(rotations)
@settings(max_examples=60, deadline=None)
def test_the_detent_torque_is_the_negative_gradient_of_its_potential(quat):
    k, rotation, eps = 0.004, matrix(quat), 1e-6
    (torque,) = pc.detent_torques(rotation[None], k)

    def potential(r):
        return -(k / 8) * np.sum(r**4)

    for i in range(3):
        w = np.zeros(3)
        w[i] = eps
        step = matrix(np.r_[np.cos(eps / 2), np.sin(eps / 2) * w / eps])  # a small rotation about axis i
        gradient = (potential(step @ rotation) - potential(step.T @ rotation)) / (2 * eps)
        assert torque[i] == pytest.approx(-gradient, abs=1e-9)


@pytest.mark.parametrize("face", list(pc.AXES))
@pytest.mark.parametrize("degrees", [0.0, 10.0, 22.5, 44.0, 90.0, -30.0])
def test_the_detent_pulls_back_by_k_sin_4a_over_4_and_is_still_at_every_quarter(face, degrees):
    axis = np.asarray(pc.AXES[face], float)
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, axis, np.radians(degrees))
    (torque,) = pc.detent_torques(matrix(quat)[None], 0.004)
    assert torque == pytest.approx(-0.004 * np.sin(4 * np.radians(degrees)) / 4 * axis, abs=1e-12)


@pytest.mark.parametrize(
    "field, value, says",
    [
        ("edge", 0.001, "cube edge: 0.001 m is not between 0.01 and 0.2 m"),
        ("mass", -1.0, r"cube mass: -1.0 kg is not in \(0, 5\]"),
    ],
)
def test_bad_cube_parameters_are_refused(field, value, says):
    with pytest.raises(ValueError, match=says):
        pc.add_to(mujoco.MjSpec(), **{field: value})
