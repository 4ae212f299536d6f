"""Every kind of bad input gets its own error, never a crash."""

import random

import pytest

from manipla.cube import Cube, CubeError, errors, moves
from tests.conftest import SOLVED


def _swap(s: str, i: int, j: int) -> str:
    chars = list(s)
    chars[i], chars[j] = chars[j], chars[i]
    return "".join(chars)


def _set(s: str, i: int, c: str) -> str:
    return s[:i] + c + s[i + 1 :]


CASES = [
    ("UUU", errors.FaceletLengthError, "54 characters, this one has 3"),
    (SOLVED + "U", errors.FaceletLengthError, "has 55"),
    (_set(SOLVED, 13, "U"), errors.RepeatedCentreError, "centres of faces UR"),
    (_set(SOLVED, 0, "X"), errors.UnknownColourError, "sticker U1 has colour 'X'"),
    (_set(SOLVED, 0, "R"), errors.ColourCountError, "colour 'U' appears 8 times"),
    # Two stickers of the URF corner exchanged: a mirror-image corner.
    (_swap(SOLVED, 8, 9), errors.InvalidCornerError, "corner URF"),
    # Two stickers of different edges exchanged, same colours overall.
    (_swap(SOLVED, 5, 19), errors.InvalidEdgeError, "edge UF show UU"),
    # One corner turned in place (U9 R1 F3 -> F3 U9 R1 read clockwise).
    (_set(_set(_set(SOLVED, 8, "F"), 9, "U"), 20, "R"), errors.TwistedCornerError, "corner is twisted"),
    # One edge flipped in place (U6 R2).
    (_swap(SOLVED, 5, 10), errors.FlippedEdgeError, "edge is flipped"),
]


@pytest.mark.parametrize("facelets, error, message", CASES)
def test_specific_error(facelets, error, message):
    with pytest.raises(error, match=message.replace("?", r"\?")):
        Cube.from_facelets(facelets)


def test_error_classes_share_one_base():
    for _, error, _ in CASES:
        assert issubclass(error, errors.InvalidCube)
        assert issubclass(error, CubeError)
        assert issubclass(error, ValueError)


def test_parity_two_edges_swapped():
    # The UR and UF edges exchanged: their U stickers look the same, so
    # exchanging the R2 and F2 stickers exchanges the whole pieces.
    s = _swap(SOLVED, 10, 19)
    with pytest.raises(errors.ParityError, match="parity"):
        Cube.from_facelets(s)


def test_duplicate_pieces_with_right_colour_counts():
    # Corners URF and DBL replaced by UFL and DRB: colour counts stay right.
    c = list(SOLVED)
    for pos, colours in ((0, "UFL"), (6, "DRB")):
        idx = [(8, 9, 20), (33, 53, 42)][pos // 6]
        for i, col in zip(idx, colours):
            c[i] = col
    with pytest.raises(errors.DuplicatePieceError, match="appears more than once"):
        Cube.from_facelets("".join(c))


def test_wrong_type():
    with pytest.raises(TypeError):
        Cube.from_facelets(54)  # type: ignore[arg-type]


@pytest.mark.parametrize("text, token", [("R U x", "x"), ("R3", "R3"), ("M2", "M2"), ("R U w", "w"), ("Rw", "Rw")])
def test_bad_moves(text, token):
    with pytest.raises(errors.MoveSyntaxError, match=f"'{token}'"):
        moves.parse(text)
    with pytest.raises(errors.MoveSyntaxError):
        Cube().apply(text)


def test_fuzz_garbage_never_crashes():
    rng = random.Random(1234)
    alphabet = "URFDLBurfdlbXx0129' \t\n\u00e9\u2019"
    for n in range(3000):
        if n % 2:
            s = "".join(rng.choice(alphabet) for _ in range(rng.choice([0, 1, 53, 54, 55, rng.randrange(80)])))
        else:
            s = Cube.random(n).facelets
            for _ in range(rng.randrange(1, 4)):
                i, j = rng.randrange(54), rng.randrange(54)
                s = _swap(s, i, j) if rng.random() < 0.7 else _set(s, i, rng.choice("URFDLBx"))
        try:
            c = Cube.from_facelets(s)
        except CubeError as e:
            assert str(e)
        else:
            assert Cube.from_facelets(c.coloured_facelets) == c
        try:
            moves.parse(s)
        except CubeError as e:
            assert str(e)


@pytest.mark.parametrize(
    "facelets, where",
    [
        ("\ud800" * 54, "sticker U1"),
        (SOLVED[:14] + "\udcff" + SOLVED[15:], "sticker R6"),
        ("  " + SOLVED[:53] + "\udcff", "sticker B9"),
    ],
)
def test_a_lone_surrogate_is_a_cube_error(facelets, where):
    # what an undecodable byte on a command line becomes; the core reads only text
    with pytest.raises(errors.FaceletCharacterError, match=f"^{where} is '\\\\ud[89abcdef]..', a lone surrogate"):
        Cube.from_facelets(facelets)
    with pytest.raises(errors.FaceletLengthError, match="this one has 60"):
        Cube.from_facelets("\ud800" * 60)
    with pytest.raises(errors.MoveSyntaxError, match="move 2 '\ufffd'"):
        moves.parse("R \ud800 U")


def test_every_other_string_for_the_core_is_checked_for_surrogates(tmp_path):
    from manipla.cube import solve, tables

    # a cache folder that is no file name: the binding's path conversion panicked
    for call in (
        lambda: tables.load(tmp_path / "\ud800", progress=False),
        lambda: tables.table_files(tmp_path / "\ud800"),
        lambda: solve(Cube(), cache=tmp_path / "\ud800"),
    ):
        with pytest.raises(errors.TableCacheError, match="is no file name: character .* is a lone surrogate"):
            call()
    assert list(tmp_path.iterdir()) == []
    # a surrogate that stands for an undecodable byte is a file name
    assert tables.table_files(tmp_path / "\udcff")[0].state == "missing"
    # the colour letters the core writes facelets with
    with pytest.raises(errors.FaceletCharacterError, match="colours must be six different characters"):
        Cube(colours="\ud800URFDL")
    for bad in ("URFDL", "URFDLBX", "URFDLU"):
        with pytest.raises(errors.FaceletCharacterError):
            Cube(colours=bad)
    assert Cube(colours="wrgyob").coloured_facelets == "w" * 9 + "r" * 9 + "g" * 9 + "y" * 9 + "o" * 9 + "b" * 9


def test_messages_quote_long_input_short():
    from manipla.cube import tables

    with pytest.raises(errors.MoveSyntaxError) as e:
        moves.parse("R " + "x" * 1_000_000)
    assert len(str(e.value)) < 200 and "(1000000 characters)" in str(e.value)
    with pytest.raises(errors.CubieArrayError) as e:
        Cube.from_cubies(range(10**5), [0] * 8, range(12), [0] * 12)
    assert len(str(e.value)) < 200 and "cp must hold 8" in str(e.value)
    with pytest.raises(ValueError) as e:
        Cube.random(10**4000)
    assert len(str(e.value)) < 100
    for call in (
        lambda: moves.Move.of("x" * 1_000_000, 1),
        lambda: moves.Move.from_index(10**5000),  # its repr alone is refused past 4300 digits
        lambda: Cube(colours="x" * 1_000_000),
        lambda: tables.load(preset="x" * 1_000_000),
    ):
        with pytest.raises(ValueError) as e:
            call()
        assert len(str(e.value)) < 150 and "Exceeds the limit" not in str(e.value), str(e.value)[:200]


def test_documented_lenient_forms():
    # docs/cube.md and manipla.cube.moves: commas separate, ’ and a backtick are primes, 2' is 2,
    # separators around a sequence and whitespace around a facelet string are ignored
    assert moves.parse(" ,R,U`, F2' \n") == moves.parse("R U' F2") == moves.parse("RU’F2")
    assert Cube.from_facelets(f"\t{SOLVED}\n ").is_solved
    with pytest.raises(errors.UnknownColourError, match="sticker U4 has colour ' '"):
        Cube.from_facelets(SOLVED[:3] + " " + SOLVED[4:])
