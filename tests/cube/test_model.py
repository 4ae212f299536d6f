"""Cube model: facelets, moves, composition, orientation."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from manipla.cube import Cube, moves
from tests.conftest import SOLVED

seeds = st.integers(min_value=0, max_value=2**64 - 1)
move_text = st.lists(st.sampled_from([f + s for f in "URFDLB" for s in ("", "2", "'")]), max_size=30).map(" ".join)


def test_solved_cube():
    c = Cube()
    assert c.is_solved
    assert c.facelets == SOLVED
    assert Cube.from_facelets(SOLVED).is_solved


def test_known_sticker_pattern_after_r():
    assert Cube.from_moves("R").facelets == "UUFUUFUUFRRRRRRRRRFFDFFDFFDDDBDDBDDBLLLLLLLLLUBBUBBUBB"


@given(seeds)
def test_facelets_round_trip(seed):
    c = Cube.random(seed)
    assert Cube.from_facelets(c.facelets) == c
    assert Cube.from_facelets(c.facelets).facelets == c.facelets


@given(seeds)
def test_cubies_round_trip(seed):
    c = Cube.random(seed)
    assert Cube.from_cubies(**c.cubies) == c


@given(move_text)
def test_sequence_then_inverse_is_identity(text):
    c = Cube.from_moves(text)
    assert c.apply(moves.invert(text)).is_solved
    assert c.compose(c.inverse()).is_solved


@given(seeds, move_text)
def test_compose_matches_apply(seed, text):
    c = Cube.random(seed)
    assert c.compose(Cube.from_moves(text)) == c.apply(text)


def test_random_is_reproducible_and_valid():
    assert Cube.random(42) == Cube.random(42)
    assert Cube.random(42) != Cube.random(43)


def test_move_parsing_and_metrics():
    assert moves.parse("  R\tU'\nF2 ") == ("R", "U'", "F2")
    assert moves.parse("RU'F2") == ("R", "U'", "F2")
    assert moves.invert("R U2 F'") == ("F", "U2", "R'")
    assert moves.qtm_length("R U2 F'") == 4
    assert Cube.from_moves("R U R' U'" * 6).is_solved


def test_any_colour_letters():
    scheme = dict(zip("URFDLB", "wrgyob"))
    c = Cube.random(5)
    painted = "".join(scheme[x] for x in c.facelets)
    d = Cube.from_facelets(painted)
    assert d == c
    assert d.coloured_facelets == painted
    assert d.orientation is None


def _held_after_y(facelets: str) -> str:
    """The stickers seen after turning the whole cube like U (y)."""
    face = {f: facelets[9 * i : 9 * i + 9] for i, f in enumerate("URFDLB")}
    clockwise = lambda s: "".join(s[3 * (2 - c) + r] for r in range(3) for c in range(3))
    anticlockwise = lambda s: "".join(s[3 * c + (2 - r)] for r in range(3) for c in range(3))
    new = {
        "U": clockwise(face["U"]),
        "D": anticlockwise(face["D"]),
        "F": face["R"],
        "R": face["B"],
        "B": face["L"],
        "L": face["F"],
    }
    return "".join(new[f] for f in "URFDLB")


def test_cube_held_in_another_orientation():
    scrambled = Cube.from_moves("R U F' L2 D B")
    held = _held_after_y(scrambled.facelets)
    c = Cube.from_facelets(held)
    assert c.orientation == "y"
    assert c.coloured_facelets == held
    # The inverse scramble B' D' L2 F U' R', with each face named as held
    # (old R is held F, old B is held R, old L is held B, old F is held L).
    assert c.apply("R' D' B2 L U' F'").is_solved


def test_rotated_solved_cube_is_solved():
    c = Cube.from_facelets(_held_after_y(SOLVED))
    assert c.is_solved
    assert c.orientation == "y"


def test_from_cubies_rejects_bad_shapes():
    from manipla.cube.errors import CubieArrayError, DuplicatePieceError

    s = Cube().cubies
    with pytest.raises(CubieArrayError, match="cp must hold 8"):
        Cube.from_cubies(s["cp"][:7], s["co"], s["ep"], s["eo"])
    with pytest.raises(DuplicatePieceError, match="URF"):
        Cube.from_cubies([0, 0, 2, 3, 4, 5, 6, 7], s["co"], s["ep"], s["eo"])
    with pytest.raises(CubieArrayError, match="out of range"):
        Cube.from_cubies(s["cp"], s["co"], [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 12], s["eo"])
