"""The cube: an immutable state with the colours it was described in."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from manipla import _cube
from manipla.cube import moves as _moves
from manipla.cube.errors import CubieArrayError, FaceletCharacterError, FaceletLengthError, brief

STANDARD_COLOURS = "URFDLB"


def _whole_cube_rotations() -> dict[str, str]:
    """Centre letters (URFDLB positions) of the standard cube under each of
    the 24 rotations, mapped to the rotation's shortest name."""
    # What each position shows after one rotation, as indices into URFDLB.
    basic = {"x": [2, 1, 3, 5, 4, 0], "y": [0, 5, 1, 3, 2, 4], "z": [4, 0, 2, 1, 3, 5]}
    found = {STANDARD_COLOURS: ""}
    frontier = [("", STANDARD_COLOURS)]
    while frontier:
        nxt = []
        for name, centres in frontier:
            for axis, perm in basic.items():
                turned = centres
                for power, suffix in enumerate(("", "2", "'")):
                    turned = "".join(turned[p] for p in perm)
                    if turned not in found:
                        new = f"{name} {axis}{suffix}".strip()
                        found[turned] = new
                        nxt.append((new, turned))
        frontier = nxt
    return found


_ROTATIONS = _whole_cube_rotations()


@dataclass(frozen=True)
class Cube:
    """A Rubik's cube state.

    Faces are named by where they are as the cube is held: the colour of
    each centre names its face, so solutions always turn the faces as held.
    ``colours`` keeps the letter of each face (URFDLB order) for output in
    the user's own colours.
    """

    state: _cube.CubeState = field(default_factory=_cube.CubeState)
    colours: str = STANDARD_COLOURS

    def __post_init__(self) -> None:
        # Checked here, not where the colours are first used: the core writes facelets with them, and
        # a lone surrogate is no text for it (a UnicodeEncodeError far from where the cube was made).
        colours = self.colours
        if colours is STANDARD_COLOURS:
            return
        if not (
            isinstance(colours, str)
            and len(colours) == 6
            and len(set(colours)) == 6
            and not any("\ud800" <= c <= "\udfff" for c in colours)
        ):
            raise FaceletCharacterError(
                f"colours must be six different characters (the faces' letters, URFDLB order), got {brief(colours)}"
            )

    @classmethod
    def from_facelets(cls, facelets: str) -> Cube:
        """Read Kociemba's 54-character facelet string (URFDLB order, any six
        colour letters; whitespace around it is ignored, whitespace inside is
        a sticker); raises a specific :class:`InvalidCube` subclass."""
        if not isinstance(facelets, str):
            raise TypeError(f"facelets must be a str, not {type(facelets).__name__}")
        try:
            state, colours = _cube.CubeState.from_facelets(facelets)
        except UnicodeEncodeError as e:  # a lone surrogate: the core reads only text
            stripped = facelets.strip()
            if len(stripped) != 54:  # the core's first check
                raise FaceletLengthError(f"a facelet string has 54 characters, this one has {len(stripped)}") from None
            i = e.start - (len(facelets) - len(facelets.lstrip()))
            raise FaceletCharacterError(
                f"sticker {'URFDLB'[i // 9]}{i % 9 + 1} is {facelets[e.start]!r}, a lone surrogate, "
                "not a character (an undecodable byte?)"
            ) from None
        return cls(state, colours)

    @classmethod
    def from_moves(cls, moves: str | Iterable[str]) -> Cube:
        """The cube reached from solved by ``moves``."""
        return cls().apply(moves)

    @classmethod
    def from_cubies(cls, cp: Iterable[int], co: Iterable[int], ep: Iterable[int], eo: Iterable[int]) -> Cube:
        """From corner/edge permutation and orientation arrays (8, 8, 12, 12)."""
        arrays = [list(map(int, a)) for a in (cp, co, ep, eo)]
        for name, a, n in zip(("cp", "co", "ep", "eo"), arrays, (8, 8, 12, 12)):
            if len(a) != n or any(not 0 <= x < 256 for x in a):
                raise CubieArrayError(
                    f"invalid cubie arrays: {name} must hold {n} small non-negative integers, got {brief(a)}"
                )
        return cls(_cube.CubeState.from_cubies(*arrays))

    @classmethod
    def random(cls, seed: int) -> Cube:
        """A uniformly random reachable state, reproducible from ``seed``."""
        if not 0 <= seed < 2**64:
            raise ValueError(f"seed must be in 0..2**64, got {brief(seed)}")
        return cls(_cube.CubeState.random(seed))

    def apply(self, moves: str | Iterable[str]) -> Cube:
        """The cube after the face turns ``moves`` (e.g. ``"R U R' U'"``)."""
        return Cube(self.state.apply_moves(_moves.indices(moves)), self.colours)

    def compose(self, other: Cube) -> Cube:
        """This cube, then the permutation ``other`` applied to it."""
        return Cube(self.state.multiply(other.state), self.colours)

    def inverse(self) -> Cube:
        """The state ``x`` with ``self.compose(x)`` solved."""
        return Cube(self.state.inverse(), self.colours)

    @property
    def is_solved(self) -> bool:
        return self.state.is_solved

    @property
    def facelets(self) -> str:
        """Facelet string in face letters URFDLB."""
        return self.state.facelets()

    @property
    def coloured_facelets(self) -> str:
        """Facelet string in the colours the cube was described with."""
        return self.state.facelets(self.colours)

    @property
    def orientation(self) -> str | None:
        """The whole-cube rotation (e.g. ``"x y2"``, ``""`` for none) that
        takes a standard-held cube to this one, when its colours are the
        letters URFDLB; None for other colour letters."""
        return _ROTATIONS.get(self.colours)

    @property
    def cubies(self) -> dict[str, list[int]]:
        """Permutation and orientation arrays: cp, co (8), ep, eo (12)."""
        s = self.state
        return {"cp": s.cp, "co": s.co, "ep": s.ep, "eo": s.eo}

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Cube) and self.state == other.state

    def __hash__(self) -> int:
        return hash(self.state)

    def __repr__(self) -> str:
        return f"Cube.from_facelets({self.coloured_facelets!r})"
