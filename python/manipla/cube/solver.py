"""Solving: Kociemba's two-phase search in the Rust core."""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass
from typing import Any

from manipla import _cube
from manipla.core import Status
from manipla.cube import moves as _moves
from manipla.cube.errors import brief
from manipla.cube.model import Cube
from manipla.cube.moves import Moves
from manipla.cube.tables import PRESETS, _ProgressBar, core_dir

CancelToken = _cube.CancelToken


class SolveStatus(Status):
    """How a search ended: one member for each of the Rust core's two status enums' members
    (``_cube.SolveStatus`` of the two-phase search, ``_cube.OptimalStatus`` of the optimal one),
    mapped member to member (:data:`FROM_CORE`), never through their names."""

    TARGET_MET = "target_met"  # a solution within max_length, or the first one when there is no target
    OPTIMAL = "optimal"  # optimal search: no shorter solution exists
    TIMEOUT = "timeout"  # the budget ran out; the best solution found is given
    EXHAUSTED = "exhausted"  # two-phase: no phase-1 length could still give a shorter solution
    CANCELLED = "cancelled"

    @classmethod
    def successes(cls) -> frozenset[Status]:
        return frozenset({cls.TARGET_MET, cls.OPTIMAL})


#: Each member of the core's status enums as the member of :class:`SolveStatus` it is.
FROM_CORE: dict[_cube.SolveStatus | _cube.OptimalStatus, SolveStatus] = {
    _cube.SolveStatus.TargetMet: SolveStatus.TARGET_MET,
    _cube.SolveStatus.Timeout: SolveStatus.TIMEOUT,
    _cube.SolveStatus.Exhausted: SolveStatus.EXHAUSTED,
    _cube.SolveStatus.Cancelled: SolveStatus.CANCELLED,
    _cube.OptimalStatus.Optimal: SolveStatus.OPTIMAL,
    _cube.OptimalStatus.Timeout: SolveStatus.TIMEOUT,
    _cube.OptimalStatus.Cancelled: SolveStatus.CANCELLED,
}


#: Bounds of the numeric arguments of :func:`solve` (inclusive). More threads
#: than cores only add overhead (the core uses at most 256); ``within`` and
#: ``max_length`` are move counts; ``max_solutions`` solutions are kept in memory.
MAX_LENGTH = 100
MAX_THREADS = 1024
MAX_WITHIN = 100
MAX_SOLUTIONS = 10**9


def _check_int(name: str, value: object, low: int, high: int) -> None:
    if not (isinstance(value, int) and not isinstance(value, bool) and low <= value <= high):
        raise ValueError(f"{name} must be an int in {low}..{high}, got {brief(value)}")


def _check_preset(preset: object) -> None:
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {PRESETS}, got {brief(preset)}")


@dataclass(frozen=True)
class Solution:
    """The result of a search.

    ``status``: ``target_met`` (a solution within ``max_length``, or the first
    solution when there is no target), ``optimal`` (optimal search: no
    shorter solution exists), ``timeout`` (the budget ran out; the best
    solution found is given), ``exhausted`` (two-phase: no phase-1 length
    could still give a shorter solution) or ``cancelled``.

    Optimal searches also give ``lower_bound`` (proven: no solution is
    shorter) and, when enumerating, ``alternatives`` (every solution found,
    shortest first) and ``enumeration_complete``.
    """

    moves: Moves | None
    status: SolveStatus
    max_length: int | None
    time_s: float
    nodes: int
    optimal: bool = False
    lower_bound: int | None = None
    alternatives: tuple[Moves, ...] = ()
    enumeration_complete: bool = False

    @property
    def found(self) -> bool:
        return self.moves is not None

    @property
    def target_met(self) -> bool:
        """The length target was met (for optimal searches: optimality proven)."""
        return self.status.ok

    @property
    def length(self) -> int:
        """Half-turn-metric length (-1 when nothing was found)."""
        return len(self.moves) if self.moves is not None else -1

    @property
    def qtm(self) -> int:
        """Quarter-turn-metric length (-1 when nothing was found)."""
        return _moves.qtm_length(self.moves) if self.moves is not None else -1

    def __str__(self) -> str:
        return " ".join(self.moves) if self.moves is not None else f"<no solution: {self.status}>"

    def to_dict(self) -> dict[str, Any]:
        return {
            "moves": " ".join(self.moves) if self.moves is not None else None,
            "length": self.length,
            "qtm": self.qtm,
            "status": self.status,
            "target_met": self.target_met,
            "max_length": self.max_length,
            "time_s": self.time_s,
            "nodes": self.nodes,
            "optimal": self.optimal,
            "lower_bound": self.lower_bound,
            "alternatives": [" ".join(a) for a in self.alternatives],
            "enumeration_complete": self.enumeration_complete,
        }


def solve(
    cube: Cube,
    max_length: int | None = 20,
    timeout: float | None = 10.0,
    threads: int | None = None,
    cancel: CancelToken | None = None,
    cache: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
    optimal: bool = False,
    all_solutions: bool = False,
    within: int = 0,
    max_solutions: int = 10000,
    preset: str = "small",
) -> Solution:
    """Find a short face-turn sequence that solves ``cube``: :func:`solve_twophase`, or
    :func:`solve_optimal` with ``optimal=True`` (one entry point for both, as the command line has).

    Two-phase (default): stops at the first solution of at most
    ``max_length`` moves (None: at the first solution), or after ``timeout``
    seconds with the best found (None: no budget). A target below about 18
    is out of the two-phase search's reach for most states: with no budget
    it then runs until every phase-1 length is tried, which can take hours
    (use ``optimal=True`` for the shortest solution).

    ``optimal=True``: IDA* proves the shortest solution (``max_length`` is
    not used). When the budget runs out, the result says ``timeout``, gives
    the proven ``lower_bound`` and the best solution found, and never claims
    optimality. ``all_solutions=True`` collects every canonical solution of
    optimal length up to optimal + ``within`` (at most ``max_solutions``;
    0 means no limit).

    ``preset`` names the tables: ``"small"`` (91 MiB in all); ``"fast"``
    (655 MB: the two-phase search's phase-1 move table, built once in about
    20 s; same solutions as ``small``, found about twice as fast); or
    ``"large"`` (886 MiB: the optimal solver's edge table, several times
    faster on hard states, built once in about 80 s; its two-phase tables
    are ``small``'s).

    ``threads`` defaults to all cores (at most ``MAX_THREADS``); with one
    thread the two-phase result is deterministic. The GIL is released while
    searching; Ctrl-C or ``cancel.cancel()`` stops the search.

    The ``timeout`` budget is the search's own: it starts once the tables
    are in memory. Loading them (about a second; the large preset's, about
    ten) or building them on first use (9 s; the large table, 80 s) comes
    before it and is not counted; call :func:`manipla.cube.tables.load`
    first to keep it out of a timed section.

    Bad arguments raise ``ValueError`` naming the argument, never
    ``OverflowError``: ``max_length`` is in 0..``MAX_LENGTH``, ``within``
    in 0..``MAX_WITHIN``, ``max_solutions`` in 0..``MAX_SOLUTIONS``; a
    ``timeout`` too large for a float is no budget.
    """
    if optimal:
        return solve_optimal(
            cube, timeout, threads, cancel, cache, progress, all_solutions, within, max_solutions, preset
        )
    _check_preset(preset)
    if all_solutions or within:
        raise ValueError("all_solutions and within apply to optimal=True searches only")
    return solve_twophase(cube, max_length, timeout, threads, cancel, cache, progress, preset)


def solve_twophase(
    cube: Cube,
    max_length: int | None = 20,
    timeout: float | None = 10.0,
    threads: int | None = None,
    cancel: CancelToken | None = None,
    cache: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
    preset: str = "small",
) -> Solution:
    """Kociemba's two-phase search: the first solution of at most ``max_length`` moves (None: the first
    solution), or the best found within ``timeout`` s (None: no budget). The arguments as in :func:`solve`."""
    timeout, threads, progress = _common(cube, timeout, threads, progress)
    _check_preset(preset)
    if max_length is not None:
        _check_int("max_length", max_length, 0, MAX_LENGTH)
    with _ProgressBar(progress) as bars:
        status, indices, nodes, seconds = _cube.solve(
            cube.state,
            core_dir(cache),
            max_length=max_length,
            timeout=timeout,
            threads=threads,
            cancel=cancel,
            progress=bars.callback(),
            preset=preset,
        )
    moves = _moves.from_indices(indices) if indices is not None else None
    return Solution(moves, FROM_CORE[status], max_length, seconds, nodes)


def solve_optimal(
    cube: Cube,
    timeout: float | None = 10.0,
    threads: int | None = None,
    cancel: CancelToken | None = None,
    cache: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
    all_solutions: bool = False,
    within: int = 0,
    max_solutions: int = 10000,
    preset: str = "small",
) -> Solution:
    """IDA*: the shortest solution, proven (or, when the budget runs out, the best found and the proven
    ``lower_bound``); with ``all_solutions``, every canonical one up to optimal + ``within``. The arguments
    as in :func:`solve`."""
    timeout, threads, progress = _common(cube, timeout, threads, progress)
    _check_preset(preset)
    return _solve_optimal(cube, timeout, threads, cancel, cache, progress, all_solutions, within, max_solutions, preset)


def _common(
    cube: object, timeout: object, threads: int | None, progress: bool | None
) -> tuple[float | None, int, bool]:
    """The checked cube and the arguments both searches take: (timeout, threads, progress)."""
    if not isinstance(cube, Cube):
        raise TypeError(f"cube must be a Cube, not {type(cube).__name__}")
    if timeout is not None:
        if not (isinstance(timeout, (int, float)) and not isinstance(timeout, bool) and timeout >= 0):
            raise ValueError(f"timeout must be a non-negative number of seconds or None, got {brief(timeout)}")
        try:
            timeout = float(timeout)
        except OverflowError:  # an int past any float: no budget
            timeout = math.inf
    if threads is None:
        threads = min(os.cpu_count() or 1, MAX_THREADS)
    _check_int("threads", threads, 1, MAX_THREADS)
    return timeout, threads, sys.stderr.isatty() if progress is None else progress


def _solve_optimal(
    cube: Cube,
    timeout: float | None,
    threads: int,
    cancel: CancelToken | None,
    cache: str | os.PathLike[str] | None,
    progress: bool,
    all_solutions: bool,
    within: int,
    max_solutions: int,
    preset: str,
) -> Solution:
    _check_int("within", within, 0, MAX_WITHIN)
    _check_int("max_solutions", max_solutions, 0, MAX_SOLUTIONS)
    with _ProgressBar(progress) as bars:
        status, found, lower, complete, nodes, seconds = _cube.solve_optimal(
            cube.state,
            core_dir(cache),
            preset=preset,
            timeout=timeout,
            threads=threads,
            cancel=cancel,
            enumerate=all_solutions,
            within=within,
            max_solutions=max_solutions,
            progress=bars.callback(),
        )
    solutions = tuple(_moves.from_indices(s) for s in found)
    return Solution(
        moves=solutions[0] if solutions else None,
        status=FROM_CORE[status],
        max_length=None,
        time_s=seconds,
        nodes=nodes,
        optimal=status == _cube.OptimalStatus.Optimal,
        lower_bound=lower,
        alternatives=solutions if all_solutions else (),
        enumeration_complete=complete,
    )


def lower_bound(cube: Cube, cache: str | os.PathLike[str] | None = None, preset: str = "small") -> int:
    """The optimal solver's heuristic for ``cube``: no solution is shorter."""
    if not isinstance(cube, Cube):
        raise TypeError(f"cube must be a Cube, not {type(cube).__name__}")
    _check_preset(preset)
    return _cube.optimal_lower_bound(cube.state, core_dir(cache), preset)


def random_scramble(seed: int, threads: int = 1) -> Moves:
    """A random-state scramble: the inverse of a solution of a uniformly
    random state (the way competition scrambles are made). ``seed`` is in
    0..2**64."""
    solution = solve(Cube.random(seed), max_length=20, timeout=None, threads=threads)
    assert solution.moves is not None
    return _moves.invert(solution.moves)
