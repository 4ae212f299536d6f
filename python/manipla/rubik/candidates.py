"""Many short solutions of one cube, for the execution-aware choice.

First the optimal search (IDA*, within its time budget): when it proves the
optimum it also collects every canonical solution up to optimum + the
length budget, and each is given in every order of its commuting
opposite-face pairs (U D or D U: same cube, different holds). When it
proves nothing in time, the two-phase candidates only.

The two-phase search returns one solution per call, so the cube is solved
as seen in each of its 24 whole-cube orientations, and its inverse too; each
solution is mapped back to the cube's own face names (and reversed for the
inverse). That gives up to 48 distinct, equally short solutions that differ
in which faces they turn when — and so in how many regrasps they need.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

from manipla.cube import Cube, Move, Moves, moves, solve

from .orientation import ROTATIONS, face_after, rotate_facelets

OPPOSITE = {"U": "D", "D": "U", "R": "L", "L": "R", "F": "B", "B": "F"}
# Orders of one solution's commuting pairs kept (2^k for k pairs; the DP's time grows with them).
MAX_ORDERS = 16


@dataclass(frozen=True)
class OptimalSearch:
    """What the optimal search proved in its budget: `status` "optimal" (`length` is the
    optimum) or "timeout" (only `lower_bound` is proven); `complete`: every solution up to
    `length` + `within` is in `solutions`."""

    status: str
    length: int | None
    lower_bound: int
    within: int
    solutions: tuple[Moves, ...]
    complete: bool
    seconds: float
    budget_s: float

    @property
    def proven(self) -> bool:
        return self.status == "optimal"

    def to_dict(self) -> dict:
        return {
            "status": self.status,
            "length": self.length,
            "lower_bound": self.lower_bound,
            "within": self.within,
            "solutions": len(self.solutions),
            "complete": self.complete,
            "seconds": round(self.seconds, 4),
            "budget_s": self.budget_s,
        }


def optimal_solutions(cube: Cube, within: int, timeout: float, max_solutions: int = 500) -> OptimalSearch:
    """Every optimal and near-optimal solution the IDA* search finds in `timeout` seconds."""
    result = solve(
        cube,
        optimal=True,
        all_solutions=True,
        within=within,
        max_solutions=max_solutions,
        timeout=timeout,
        threads=None,
        progress=False,
    )
    if result.status != "optimal":
        if result.lower_bound is None:  # an optimal search always proves one
            raise RuntimeError(f"the optimal search ended {result.status} without a lower bound")
        return OptimalSearch(result.status, None, result.lower_bound, within, (), False, result.time_s, timeout)
    found: dict[Moves, None] = {}
    for solution in result.alternatives:
        for order in commuting_orders(solution):
            found.setdefault(order)
    return OptimalSearch(
        "optimal",
        result.length,
        result.length,
        within,
        tuple(found),
        result.enumeration_complete,
        result.time_s,
        timeout,
    )


def commuting_orders(solution: Moves) -> list[Moves]:
    """`solution` with each adjacent opposite-face pair in either order (at most MAX_ORDERS)."""
    pairs, k = [], 0
    while k + 1 < len(solution):
        if OPPOSITE[solution[k].face] == solution[k + 1].face:
            pairs.append(k)
            k += 2
        else:
            k += 1
    out = []
    for flips in product((False, True), repeat=len(pairs)):
        order = list(solution)
        for k, flip in zip(pairs, flips):
            if flip:
                order[k], order[k + 1] = order[k + 1], order[k]
        out.append(tuple(order))
        if len(out) == MAX_ORDERS:
            break
    return out


def candidate_solutions(cube: Cube, max_length: int = 20, timeout: float = 1.0, variants: int = 48) -> list[Moves]:
    """Distinct two-phase solutions (shortest first, in discovery order within a length)."""
    found: dict[Moves, None] = {}
    for k in range(min(variants, 2 * len(ROTATIONS))):
        R, inverse = ROTATIONS[k // 2], bool(k % 2)
        held = cube.inverse() if inverse else cube
        seen = Cube.from_facelets(rotate_facelets(held.facelets, R))
        result = solve(seen, max_length=max_length, timeout=timeout, threads=1)
        if result.moves is None:
            continue
        mapped = tuple(Move.of(face_after(R.T, m.face), m.power) for m in result.moves)
        if inverse:
            mapped = moves.invert(mapped)
        if cube.apply(mapped).is_solved:
            found.setdefault(mapped)
    return sorted(found, key=len)
