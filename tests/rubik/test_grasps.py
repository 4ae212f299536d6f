import numpy as np
import pytest
from hypothesis import given, strategies as st

from manipla.rubik.grasps import ALL_GRASPS, Grasp, compatible, grasp_frame
from manipla.rubik.orientation import NORMALS

S, JAW = 0.057, 0.015
grasps = st.sampled_from(ALL_GRASPS)


def test_eight_grasps_per_face():
    assert len(ALL_GRASPS) == 48 == len(set(ALL_GRASPS))
    for face in "URFDLB":
        assert sum(g.face == face for g in ALL_GRASPS) == 8


@given(grasps)
def test_grasp_frames_approach_along_the_inward_normal_at_the_held_layers_middle(g):
    T = grasp_frame(g, S)
    R, p = T[:3, :3], T[:3, 3]
    n = NORMALS[g.face]
    assert np.allclose(R.T @ R, np.eye(3)) and np.isclose(np.linalg.det(R), 1)
    assert np.allclose(R[:, 2], -n)
    assert np.isclose(R[:, 0] @ n, 0)
    # F_f1 sits at the middle of the face's layer, F_f2 at the middle of two layers.
    assert np.allclose(p, n * {1: S / 3, 2: S / 6}[g.depth])


@given(grasps, st.integers(-3, 3))
def test_rolling_with_the_layer_turns_the_jaws_with_it(g, k):
    assert g.rolled(k).rolled(-k) == g
    assert g.rolled(4) == g
    if k % 2:
        assert np.isclose(g.rolled(k).jaw_axis() @ g.jaw_axis(), 0)


@given(grasps, grasps)
def test_compatibility_is_symmetric_and_excludes_one_face_twice(a, b):
    assert compatible(a, b, S, JAW) == compatible(b, a, S, JAW)
    if a.face == b.face:
        assert not compatible(a, b, S, JAW)


def test_known_compatibilities():
    assert compatible(Grasp("R", 0, 1), Grasp("L", 1, 2), S, JAW)  # opposite faces: the turning hold
    assert abs(Grasp("U", 0, 1).jaw_axis() @ NORMALS["R"]) == 1
    assert not compatible(Grasp("U", 0, 1), Grasp("R", 0, 1), S, JAW)  # U's jaws close on R's face
    u = Grasp("U", 0, 2)
    side = next(g for g in ALL_GRASPS if g.face == "F" and g.depth == 2 and abs(g.jaw_axis() @ u.jaw_axis()) == 1)
    assert not compatible(u, side, S, JAW)  # two deep grasps' jaw strips cross at the centre
    assert compatible(u, side.with_depth(1), S, JAW)  # a one-layer strip stops short of it


def test_invalid_grasps_are_rejected():
    for bad in (("X", 0, 1), ("U", 4, 1), ("U", 0, 3)):
        with pytest.raises(ValueError, match="invalid grasp"):
            Grasp(*bad)
