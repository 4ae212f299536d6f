"""The first number in a loaded YAML/JSON document that is not finite, and where it is.

JSON Schema's "number" admits NaN and infinity (YAML writes them `.nan`,
`.inf`), and a NaN compares false with every bound, so `minimum` and
`maximum` let it through too. Left in, it surfaces far from its field — a
reduction over an empty array, a plan that silently ignores an obstacle.
Every file format is walked once, before its schema, so the error names
the field.
"""

from __future__ import annotations

import math


def first_non_finite(data: object, path: str = "") -> tuple[str, float] | None:
    """(the "a/0/b" path of the first NaN or infinity in `data`, its value), or None."""
    if isinstance(data, float) and not math.isfinite(data):
        return path or "(top level)", data
    if isinstance(data, dict):
        items = ((str(k), v) for k, v in data.items())
    elif isinstance(data, (list, tuple)):
        items = ((str(i), v) for i, v in enumerate(data))
    else:
        return None
    for key, value in items:
        found = first_non_finite(value, f"{path}/{key}" if path else key)
        if found is not None:
            return found
    return None
