"""Many short solutions of one cube, for the execution-aware choice.

The two-phase search returns one solution per call, so the cube is solved
as seen in each of its 24 whole-cube orientations, and its inverse too; each
solution is mapped back to the cube's own face names (and reversed for the
inverse). That gives up to 48 distinct, equally short solutions that differ
in which faces they turn when — and so in how many regrasps they need.
"""

from __future__ import annotations

from manipla.cube import Cube, moves, solve

from .orientation import ROTATIONS, face_after, parse_move, rotate_facelets


def candidate_solutions(cube: Cube, max_length: int = 20, timeout: float = 1.0,
                        variants: int = 48) -> list[tuple[str, ...]]:
    """Distinct solutions (shortest first, in discovery order within a length)."""
    found: dict[tuple[str, ...], None] = {}
    for k in range(min(variants, 2 * len(ROTATIONS))):
        R, inverse = ROTATIONS[k // 2], bool(k % 2)
        held = cube.inverse() if inverse else cube
        seen = Cube.from_facelets(rotate_facelets(held.facelets, R))
        result = solve(seen, max_length=max_length, timeout=timeout, threads=1)
        if result.moves is None:
            continue
        mapped = tuple(face_after(R.T, parse_move(m)[0]) + m[1:] for m in result.moves)
        if inverse:
            mapped = moves.invert(mapped)
        if cube.apply(mapped).is_solved:
            found.setdefault(mapped)
    return sorted(found, key=len)
