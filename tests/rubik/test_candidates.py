"""The planner's candidates include the optimum: on short scrambles whose distance a
breadth-first search certifies, the chosen solution turns no more faces than the optimum
unless a longer one is faster to execute, and the plan's summary says which it is."""

import pytest
from hypothesis import given, settings, strategies as st

from manipla.cube import Cube, moves
from manipla.rubik.candidates import commuting_orders, optimal_solutions
from manipla.rubik.choice import choose
from manipla.rubik.command import _summary, _summary_text
from manipla.rubik.orientation import ROTATIONS
from manipla.rubik.planfile import plan_to_dict
from manipla.rubik.planner import RubikOptions, plan_rubik
from manipla.rubik.stand import stand_poses, start_costs

FACE_TURNS = [f + s for f in "URFDLB" for s in ("", "'", "2")]
ELEVEN = "R U R' U' F2 D L' B2 U2 R' F"  # two-phase alone: 18 face turns; optimal: 11


def _ball(cube: Cube, depth: int) -> dict[Cube, int]:
    """Every state within `depth` face turns of `cube`, with its distance (breadth first)."""
    seen, frontier = {cube: 0}, [cube]
    for d in range(1, depth + 1):
        frontier = list(dict.fromkeys(n for c in frontier for n in (c.apply([m]) for m in FACE_TURNS) if n not in seen))
        seen.update((c, d) for c in frontier)
    return seen


@pytest.fixture(scope="module")
def solved_ball():
    return _ball(Cube(), 4)


def _distance(cube: Cube, solved_ball, depth: int) -> int:
    """The exact distance to solved, met in the middle: certain up to 4 + `depth`."""
    meets = [d + solved_ball[c] for c, d in _ball(cube, depth).items() if c in solved_ball]
    assert meets, "the scramble is farther than the balls reach"
    return min(meets)


@pytest.fixture(scope="module")
def start(cell, graph):
    g, _ = graph
    return start_costs(g, stand_poses(cell, ROTATIONS[0]))[0]


def _assert_optimal_unless_faster(choice, cube: Cube, optimum: int):
    assert choice.optimum.proven and choice.optimum.length == optimum
    assert len(choice.shortest.moves) == optimum
    chosen = choice.ranked[0]
    assert len(chosen.moves) == optimum or chosen.cost < choice.shortest.cost
    assert cube.apply(chosen.moves).is_solved


@pytest.mark.parametrize(
    "scramble, depth",
    [
        ("U D R2 F'", 1),
        ("R L' U2 B D2 F", 2),
        ("F2 R U' L D B' R2", 3),
        ("R U F' L2 D B R2 U'", 4),
    ],
)
def test_short_scrambles_are_solved_with_the_optimum(scramble, depth, solved_ball, graph, start, tables_dir):
    cube = Cube.from_moves(scramble)
    choice = choose(cube, graph[1], start, RubikOptions())
    _assert_optimal_unless_faster(choice, cube, _distance(cube, solved_ball, depth))


@settings(max_examples=8)
@given(scramble=st.lists(st.sampled_from(FACE_TURNS), min_size=1, max_size=6))
def test_random_short_scrambles_are_solved_with_the_optimum(scramble, solved_ball, graph, start, tables_dir):
    cube = Cube.from_moves(scramble)
    if not cube.is_solved:
        choice = choose(cube, graph[1], start, RubikOptions())
        _assert_optimal_unless_faster(choice, cube, _distance(cube, solved_ball, 2))


def test_when_the_optimum_is_not_proven_in_time_the_two_phase_candidates_stand(graph, start, tables_dir):
    cube = Cube.random(3)
    choice = choose(cube, graph[1], start, RubikOptions(optimal_time=0.05))
    assert choice.optimum.status == "timeout" and choice.optimum.length is None
    assert choice.ranked and 1 <= choice.optimum.lower_bound <= len(choice.shortest.moves)
    assert cube.apply(choice.ranked[0].moves).is_solved


@pytest.fixture(scope="module")
def eleven(cell, graph, tables_dir):
    """The plan of the 11-move scramble, straight waypoints (the choice is what is tested)."""
    return plan_to_dict(plan_rubik(Cube.from_moves(ELEVEN), cell, RubikOptions(realise=False)))


def test_the_eleven_move_scramble_plans_eleven_turns_or_says_why(eleven):
    assert eleven["status"] == "success", eleven["reason"]
    turns = [s["params"]["move"] for s in eleven["steps"] if s["skill"] == "Turn"]
    text = _summary_text(_summary(eleven), None)
    assert eleven["estimates"]["shortest"]["length"] == 11 and "shortest (proven optimal)" in text
    assert len(turns) <= 11 or f"{len(turns) - 11} move(s) longer than the shortest" in text
    assert Cube.from_moves(ELEVEN).apply(turns).is_solved


def test_a_summary_claims_optimality_only_when_it_was_proven(eleven):
    timed_out = optimal_solutions(Cube.from_moves(ELEVEN), 1, timeout=1e-4)
    assert timed_out.status == "timeout"
    text = _summary_text(_summary(eleven | {"stats": eleven["stats"] | {"optimal": timed_out.to_dict()}}), None)
    assert "shortest found, not proven" in text and "proven optimal" not in text
    assert f"no solution is shorter than {timed_out.lower_bound} moves" in text
    older = {k: v for k, v in eleven["stats"].items() if k != "optimal"}  # a plan file from before the search
    text = _summary_text(_summary(eleven | {"stats": older}), None)
    assert "shortest candidate" in text and "optimal" not in text


@given(st.lists(st.sampled_from(FACE_TURNS), max_size=12))
def test_commuting_orders_all_reach_the_same_cube(sequence):
    orders = commuting_orders(moves.parse(sequence))
    assert orders[0] == tuple(sequence) and len(set(orders)) == len(orders)
    target = Cube().apply(sequence)
    assert all(Cube().apply(o) == target and sorted(o) == sorted(sequence) for o in orders)


def test_each_opposite_pair_gives_both_orders():
    assert set(commuting_orders(moves.parse("U D' R L2 F"))) == {
        ("U", "D'", "R", "L2", "F"),
        ("D'", "U", "R", "L2", "F"),
        ("U", "D'", "L2", "R", "F"),
        ("D'", "U", "L2", "R", "F"),
    }
