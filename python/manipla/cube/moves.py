"""Face turns in Singmaster notation, half-turn metric.

A move is a :class:`Move`, one of the 18 face turns; it is also its token
(``Move.R_PRIME == "R'"``), so it prints, joins and is written to JSON as
one. A move sequence is a tuple of moves such as ``(Move.R, Move.U_PRIME,
Move.F2)``, the type the cube package hands other packages. A string is
read as Singmaster notation:

- a face letter ``U R F D L B``, then nothing (a clockwise quarter turn),
  ``'`` (counter-clockwise) or ``2`` (half turn); ``’`` and a backtick are
  read as ``'``, and ``2'`` as ``2``;
- tokens are separated by whitespace or commas, or written together
  (``"RU'F2"``); whitespace and commas around them are ignored.

Anything else is rejected with :class:`~manipla.cube.errors.MoveSyntaxError`,
which names the move number and quotes the token (cut when long).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from enum import Enum

from manipla import _cube
from manipla.cube.errors import brief

FACES = "URFDLB"
_SURROGATE = re.compile("[\ud800-\udfff]")
_SUFFIX = ("", "2", "'")


class Move(str, Enum):
    """One face turn: ``face`` (URFDLB) and ``power`` (1 clockwise quarter, 2 half, 3 counter-clockwise
    quarter), in the core's index order ``3 * face + power - 1``. Equal to its token, as a str."""

    U = "U"
    U2 = "U2"
    U_PRIME = "U'"
    R = "R"
    R2 = "R2"
    R_PRIME = "R'"
    F = "F"
    F2 = "F2"
    F_PRIME = "F'"
    D = "D"
    D2 = "D2"
    D_PRIME = "D'"
    L = "L"
    L2 = "L2"
    L_PRIME = "L'"
    B = "B"
    B2 = "B2"
    B_PRIME = "B'"

    @classmethod
    def from_index(cls, index: int) -> Move:
        """The move of core index ``index`` (0..18)."""
        if not (isinstance(index, int) and 0 <= index < 18):
            raise ValueError(f"move index {brief(index)} is not in 0..18")
        return _BY_INDEX[index]

    @classmethod
    def of(cls, face: str, power: int) -> Move:
        """The turn of ``face`` by ``power`` (1, 2, 3)."""
        if not (isinstance(face, str) and len(face) == 1 and face in FACES and power in (1, 2, 3)):
            raise ValueError(f"no face turn of face {brief(face)} with power {brief(power)}")
        return _BY_INDEX[3 * FACES.index(face) + power - 1]

    @property
    def face(self) -> str:
        return self.value[0]

    @property
    def power(self) -> int:
        return _SUFFIX.index(self.value[1:]) + 1

    @property
    def core_index(self) -> int:
        """``3 * face + power - 1`` (faces URFDLB), the Rust core's number of the move."""
        return 3 * FACES.index(self.face) + self.power - 1

    @property
    def inverse(self) -> Move:
        return Move.of(self.face, 4 - self.power)

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)


_BY_INDEX: tuple[Move, ...] = tuple(Move)
assert all(m.value == f + s for m, (f, s) in zip(_BY_INDEX, ((f, s) for f in FACES for s in _SUFFIX)))

#: A move sequence as the cube package hands it out.
Moves = tuple[Move, ...]


def from_indices(indices: Iterable[int]) -> Moves:
    """The moves of core indices (as the Rust core gives them; each in 0..18)."""
    return tuple(map(_BY_INDEX.__getitem__, indices))


def _indices(text: str | Iterable[str]) -> list[int]:
    if not isinstance(text, str):
        tokens = tuple(text)
        if all(isinstance(m, Move) for m in tokens):  # parsed already: nothing to read again
            return [m.core_index for m in tokens]  # type: ignore[attr-defined]
        text = " ".join(tokens)
    try:
        return _cube.parse_moves(text)
    except UnicodeEncodeError:
        # A lone surrogate (an undecodable byte) is no text for the core: as
        # U+FFFD it is rejected like any other bad token, at its move number.
        return _cube.parse_moves(_SURROGATE.sub("\ufffd", text))


def parse(text: str | Iterable[str]) -> Moves:
    """The moves of a sequence, normalised (``"R2'"`` is ``Move.R2``): parse once, at the boundary."""
    return from_indices(_indices(text))


def indices(text: str | Iterable[str]) -> list[int]:
    """Move indices ``3 * face + power - 1`` (faces URFDLB)."""
    return _indices(text)


def invert(text: str | Iterable[str]) -> Moves:
    """The sequence that undoes ``text``."""
    return from_indices(3 * (i // 3) + 2 - i % 3 for i in reversed(indices(text)))


def qtm_length(text: str | Iterable[str]) -> int:
    """Length in the quarter-turn metric (a half turn counts twice)."""
    return sum(2 if i % 3 == 1 else 1 for i in indices(text))
