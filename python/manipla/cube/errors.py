"""Why a cube or a move sequence was rejected: one class per check.

Every class derives from :class:`CubeError` (an ``InputError``, so a ``ValueError``); the message
names what is wrong and where, and stays short however long the input (a
long token or value is cut, with its length given). The Rust core raises
these by name.
"""

from ..core import InputError

#: The most characters of the user's input that a message quotes.
QUOTE_LIMIT = 40


def brief(value: object, limit: int = QUOTE_LIMIT) -> str:
    """``repr(value)`` for an error message, cut to about ``limit`` characters
    (an int too long to print is named by its size)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 3 * limit:
        return f"an int of {value.bit_length()} bits"
    text = repr(value)
    if len(text) <= limit:
        return text
    return f"{text[:limit]}… ({len(text)} characters)"


class CubeError(InputError):
    """Base class of every error about a cube description or moves."""


class InvalidCube(CubeError):
    """The description is not a reachable state of a real cube."""


class FaceletLengthError(InvalidCube):
    """The facelet string does not have 54 characters."""


class FaceletCharacterError(InvalidCube):
    """The facelet string holds something that is not a character: a lone
    surrogate (which is what an undecodable byte on a command line becomes);
    or the colour letters a ``Cube`` is made with are not six different
    characters."""


class RepeatedCentreError(InvalidCube):
    """Two centres show the same colour."""


class UnknownColourError(InvalidCube):
    """A sticker has a colour that no centre has."""


class ColourCountError(InvalidCube):
    """A colour does not appear exactly nine times."""


class InvalidCornerError(InvalidCube):
    """Three corner stickers form no real corner."""


class InvalidEdgeError(InvalidCube):
    """Two edge stickers form no real edge."""


class DuplicatePieceError(InvalidCube):
    """A cubie appears twice (so another is missing)."""


class TwistedCornerError(InvalidCube):
    """Corner orientations do not sum to 0 mod 3."""


class FlippedEdgeError(InvalidCube):
    """Edge orientations have an odd sum."""


class ParityError(InvalidCube):
    """Corner and edge permutations have different parity."""


class CubieArrayError(InvalidCube):
    """Cubie arrays out of range or of the wrong shape."""


class MoveSyntaxError(CubeError):
    """A move token is not in Singmaster notation."""


class TableCacheError(CubeError, OSError):
    """A table file cannot be written (or its folder created)."""
