"""Which solution to execute: every candidate timed by the DP, cheapest first.

The candidates are the optimal and near-optimal solutions when the optimal
search proves the optimum in its budget, else (or besides, when that search
could not collect them all) the shortest two-phase ones the time allows
(candidates.py). A longer solution ranks first only when the DP finds it
faster to execute; `shortest` is kept to report the difference.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from manipla.cube import Cube, Moves, solve

from .candidates import OptimalSearch, candidate_solutions, optimal_solutions
from .sequencer import Sequence, Sequencer

if TYPE_CHECKING:
    from .planner import RubikOptions


@dataclass(frozen=True)
class Choice:
    ranked: list[Sequence]  # executable candidates, least estimated time first
    shortest: Sequence | None  # fewest face turns (then least time)
    fixed: Sequence | None  # the first two-phase solution under the fixed policy
    candidates: int
    optimum: OptimalSearch | None  # None: no optimal search (the fixed policy, or optimal_time 0)
    seconds: dict = field(default_factory=dict)  # the stages' times: solve, sequence


def choose(cube: Cube, sequencer: Sequencer, start: np.ndarray, options: RubikOptions) -> Choice:
    """Candidates for `cube`, each timed from the start costs `start` (per grasp state)."""
    t0 = time.perf_counter()
    first = _first_solution(cube)
    candidates, optimum = ([first], None) if options.policy == "fixed" else _candidates(cube, first, options)
    t1 = time.perf_counter()
    fixed = sequencer.fixed_policy(first, start)
    if options.policy == "fixed":
        evaluated = [] if fixed is None else [fixed]
    else:
        evaluated = [s for s in (sequencer.best(m, start) for m in candidates) if s is not None]
    shortest = min(evaluated, key=lambda s: (len(s.moves), s.cost), default=None)
    seconds = {"solve": round(t1 - t0, 4), "sequence": round(time.perf_counter() - t1, 4)}
    return Choice(sorted(evaluated, key=lambda s: s.cost), shortest, fixed, len(candidates), optimum, seconds)


def _first_solution(cube: Cube) -> Moves:
    """The two-phase solver's first solution (found in well under a millisecond)."""
    moves = solve(cube, max_length=None, timeout=None, threads=1).moves
    if moves is None:  # without a length target or a budget the search ends with one
        raise RuntimeError("the two-phase solver found no solution")
    return moves


def _candidates(cube: Cube, first: Moves, options: RubikOptions) -> tuple[list[Moves], OptimalSearch | None]:
    """The optimal and near-optimal solutions (when the optimal search proves the optimum in its
    budget), then, unless those are every solution up to optimum + length budget, the shortest
    two-phase solutions the time allows, many views of each length."""
    optimum = optimal_solutions(cube, options.length_budget, options.optimal_time) if options.optimal_time else None
    found = dict.fromkeys(optimum.solutions if optimum else ())
    if optimum and optimum.proven and optimum.complete:
        return list(found), optimum
    best = solve(cube, max_length=18, timeout=options.solver_time / 2, threads=None).moves or first
    proven = optimum.length if optimum and optimum.proven else None
    shortest = len(best) if proven is None else min(len(best), proven)
    limit = shortest + options.length_budget
    found.setdefault(best)
    per_view = options.solver_time / 4 / options.variants
    for length in sorted({len(best), limit}):
        for moves in candidate_solutions(cube, max_length=length, timeout=per_view, variants=options.variants):
            found.setdefault(moves)
    found.setdefault(first)
    return [m for m in found if len(m) <= limit] or [first], optimum
