"""Rubik's cube model and solvers.

>>> from manipla.cube import Cube, solve
>>> cube = Cube.from_moves("R U R' U'")
>>> solution = solve(cube, max_length=20)
>>> cube.apply(solution.moves).is_solved
True
"""

from manipla.cube import errors, moves
from manipla.cube.errors import CubeError, InvalidCube, MoveSyntaxError
from manipla.cube.model import Cube
from manipla.cube.moves import Move, Moves
from manipla.cube.solver import (
    CancelToken,
    Solution,
    SolveStatus,
    lower_bound,
    random_scramble,
    solve,
    solve_optimal,
    solve_twophase,
)

__all__ = [
    "CancelToken",
    "Cube",
    "CubeError",
    "InvalidCube",
    "Move",
    "MoveSyntaxError",
    "Moves",
    "Solution",
    "SolveStatus",
    "errors",
    "lower_bound",
    "moves",
    "random_scramble",
    "solve",
    "solve_optimal",
    "solve_twophase",
]
