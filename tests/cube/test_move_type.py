"""The cube package's move type: what it hands other packages, parsed once."""

import json

from manipla import _cube
from manipla.cube import Cube, Move, moves, solve


def test_each_move_is_the_cores_move_of_its_index():
    assert len(Move) == 18
    for i, move in enumerate(Move):
        assert Move.from_index(i) is move and move.core_index == i
        assert _cube.format_moves([i]) == move == str(move) == f"{move}"
        assert _cube.parse_moves(move) == [i]
        assert Move.of(move.face, move.power) is move
        assert Cube().apply((move, move.inverse)).is_solved


def test_a_move_is_its_token():
    assert Move.R_PRIME == "R'" and hash(Move.R_PRIME) == hash("R'") and {"R'": 1}[Move.R_PRIME] == 1
    assert " ".join(moves.parse("R U2 F'")) == "R U2 F'"
    assert json.dumps(list(moves.parse("R U'"))) == '["R", "U\'"]'


def test_parse_and_invert_give_moves():
    parsed = moves.parse("R2' U")
    assert parsed == (Move.R2, Move.U) and all(type(m) is Move for m in parsed)
    assert moves.invert(parsed) == (Move.U_PRIME, Move.R2)
    assert all(type(m) is Move for m in moves.invert("R U"))


def test_moves_apply_as_their_tokens_do():
    sequence = moves.parse("R U R' U' F2 D B' L2")
    assert Cube().apply(sequence) == Cube().apply("R U R' U' F2 D B' L2")


def test_a_solution_is_a_sequence_of_moves(tables_dir):
    solution = solve(Cube.from_moves("R U F'"), max_length=20, threads=1)
    assert solution.moves is not None and all(type(m) is Move for m in solution.moves)
    assert solution.to_dict()["moves"] == " ".join(solution.moves)
