"""Optimal solving through the Python API and the CLI."""

import json

import pytest

from manipla.cli import main
from manipla.cube import Cube, lower_bound, solve


@pytest.fixture(scope="module")
def optimal_tables(tables_dir):
    from manipla.cube import tables

    return tables.load(tables_dir, progress=False, optimal=True)


@pytest.mark.parametrize("scramble, length", [("", 0), ("R", 1), ("R U R' U'", 4), ("R U F' L2 D B R2 U'", 8)])
def test_optimal_lengths(optimal_tables, scramble, length):
    c = Cube.from_moves(scramble)
    sol = solve(c, optimal=True, threads=2)
    assert sol.status == "optimal" and sol.optimal and sol.target_met
    assert sol.length == length == sol.lower_bound
    assert c.apply(sol.moves).is_solved


def test_lower_bound_is_admissible(optimal_tables):
    c = Cube.from_moves("R U F' L2 D B R2 U'")
    assert lower_bound(c) <= 8


def test_all_optimal_solutions(optimal_tables):
    c = Cube.from_moves("R L")
    sol = solve(c, optimal=True, all_solutions=True, threads=2)
    assert sol.enumeration_complete
    assert sol.alternatives == (("R'", "L'"),)


def test_timeout_reports_bound_without_claiming(optimal_tables):
    c = Cube.random(1)
    sol = solve(c, optimal=True, timeout=0.3, threads=2)
    assert sol.status == "timeout" and not sol.optimal and not sol.target_met
    assert 1 <= sol.lower_bound <= 20
    assert c.apply(sol.moves).is_solved


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"within": -1}, "within"),
        ({"within": 2**70}, "within must be an int in 0..100, got 1180591620717411303424"),
        ({"max_solutions": 2**70}, "max_solutions must be an int in 0..1000000000"),
    ],
)
def test_bad_enumeration_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        solve(Cube.from_moves("R"), optimal=True, all_solutions=True, **kwargs)


def test_cli_optimal_json(optimal_tables, capsys):
    code = main(["cube", "solve", "--moves", "R U2 D' B D'", "--optimal", "--json", "--threads", "2"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["optimal"] and data["length"] == 5 == data["lower_bound"]


def test_solution_limit_is_respected(optimal_tables):
    c = Cube.from_moves("R2 L2 U2 D2 F2 B2")  # 18 solutions within +2
    sol = solve(c, optimal=True, all_solutions=True, within=2, max_solutions=3, threads=2)
    assert len(sol.alternatives) == 3 and not sol.enumeration_complete
    assert all(c.apply(a).is_solved for a in sol.alternatives)


def test_enumeration_options_need_optimal():
    with pytest.raises(ValueError, match="optimal=True"):
        solve(Cube.from_moves("R"), all_solutions=True)
