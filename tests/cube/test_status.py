"""The Rust core's statuses cross the binding as enums, and SolveStatus maps each member."""

import json

import pytest

from manipla import _cube
from manipla.core import Status
from manipla.cube import CancelToken, Cube, SolveStatus
from manipla.cube.solver import FROM_CORE


def test_every_core_member_maps_to_a_solve_status():
    core = [*_cube.SolveStatus.members(), *_cube.OptimalStatus.members()]
    assert len(core) == 7 and all(not isinstance(m, str) for m in core)
    assert set(FROM_CORE) == set(core)
    assert {FROM_CORE[m] for m in core} == set(SolveStatus)
    expected = {
        _cube.SolveStatus.TargetMet: "target_met",
        _cube.SolveStatus.Timeout: "timeout",
        _cube.SolveStatus.Exhausted: "exhausted",
        _cube.SolveStatus.Cancelled: "cancelled",
        _cube.OptimalStatus.Optimal: "optimal",
        _cube.OptimalStatus.Timeout: "timeout",
        _cube.OptimalStatus.Cancelled: "cancelled",
    }
    for member in core:
        status = FROM_CORE[member]
        assert isinstance(status, SolveStatus) and isinstance(status, Status)
        assert status == expected[member] and str(status) == expected[member]
        assert json.dumps(status) == json.dumps(expected[member])
    assert {s for s in SolveStatus if s.ok} == {SolveStatus.TARGET_MET, SolveStatus.OPTIMAL}


def test_the_two_enums_are_distinct_types():
    assert _cube.SolveStatus.Timeout != _cube.OptimalStatus.Timeout
    assert int(_cube.SolveStatus.TargetMet) == 0 and int(_cube.OptimalStatus.Cancelled) == 2


def test_two_phase_search_returns_an_enum_member(tables_dir):
    state = Cube.from_moves("R U R' U'").state
    status, found, _, _ = _cube.solve(state, str(tables_dir), max_length=20)
    assert type(status) is _cube.SolveStatus and status == _cube.SolveStatus.TargetMet and found
    token = CancelToken()
    token.cancel()
    status, *_ = _cube.solve(Cube.random(3).state, str(tables_dir), max_length=12, cancel=token)
    assert type(status) is _cube.SolveStatus and FROM_CORE[status] == "cancelled"


@pytest.fixture(scope="module")
def optimal_tables(tables_dir):
    from manipla.cube import tables

    return tables.load(tables_dir, progress=False, optimal=True)


def test_optimal_search_returns_an_enum_member(optimal_tables, tables_dir):
    status, *_ = _cube.solve_optimal(Cube.from_moves("R U").state, str(tables_dir))
    assert type(status) is _cube.OptimalStatus and status == _cube.OptimalStatus.Optimal
    assert FROM_CORE[status] is SolveStatus.OPTIMAL
