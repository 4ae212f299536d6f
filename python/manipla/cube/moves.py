"""Face turns in Singmaster notation, half-turn metric.

A move sequence is a tuple of tokens such as ``("R", "U'", "F2")``. A
string is read as Singmaster notation:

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

from manipla import _cube

FACES = "URFDLB"
_SURROGATE = re.compile("[\ud800-\udfff]")


def _indices(text: str | Iterable[str]) -> list[int]:
    if not isinstance(text, str):
        text = " ".join(text)
    try:
        return _cube.parse_moves(text)
    except UnicodeEncodeError:
        # A lone surrogate (an undecodable byte) is no text for the core: as
        # U+FFFD it is rejected like any other bad token, at its move number.
        return _cube.parse_moves(_SURROGATE.sub("\ufffd", text))


def parse(text: str | Iterable[str]) -> tuple[str, ...]:
    """Normalised tokens of a move sequence (``"R2'"`` becomes ``"R2"``)."""
    return tuple(_cube.format_moves(_indices(text)).split())


def indices(text: str | Iterable[str]) -> list[int]:
    """Move indices ``3 * face + power - 1`` (faces URFDLB)."""
    return _indices(text)


def invert(text: str | Iterable[str]) -> tuple[str, ...]:
    """The sequence that undoes ``text``."""
    inverse = [3 * (i // 3) + 2 - i % 3 for i in reversed(indices(text))]
    return tuple(_cube.format_moves(inverse).split())


def qtm_length(text: str | Iterable[str]) -> int:
    """Length in the quarter-turn metric (a half turn counts twice)."""
    return sum(2 if i % 3 == 1 else 1 for i in indices(text))
