"""Each skill's parameters are a typed struct in memory and the same JSON object in the plan file.

`data/plan_dict_params.json` was written by the planner before the parameters were typed (they were
dicts then; `R U' F2`, straight waypoints); `examples/rubik/plan_short.json` is an older plan still,
whose Localize step does not say where the cube is.
"""

import json
from pathlib import Path

import pytest

from manipla.cube import Cube, Move
from manipla.rubik.grasps import Grasp
from manipla.rubik.params import (
    PARAMS,
    GraspParams,
    HoldParams,
    LocalizeParams,
    ReachParams,
    ReleaseParams,
    TransferParams,
    TurnParams,
    params_from_dict,
)
from manipla.rubik.planfile import plan_to_dict, read_plan, skills_from_dict
from manipla.rubik.planner import RubikOptions, plan_rubik
from manipla.skills import RawParams

from tests.conftest import EXAMPLES

BEFORE = Path(__file__).parent / "data" / "plan_dict_params.json"
SCRAMBLE = "R U' F2"  # the scramble BEFORE was planned for
QUICK = RubikOptions(realise=False, optimal_time=0.5, solver_time=0.5, variants=4)
SKILLS = {"Localize", "Reach", "Grasp", "Release", "Turn", "Hold", "Transfer"}


def _keys(data: dict) -> dict[str, set[tuple[str, ...]]]:
    """The parameter keys (in order) each skill's steps have."""
    out: dict[str, set[tuple[str, ...]]] = {}
    for step in data["steps"]:
        out.setdefault(step["skill"], set()).add(tuple(step["params"]))
    return out


@pytest.mark.parametrize("path", [BEFORE, EXAMPLES / "rubik" / "plan_short.json"], ids=["dict-params", "short"])
def test_every_step_of_an_older_plan_file_reads_as_its_struct_and_writes_back_the_same(path):
    data = read_plan(path)
    assert {s["skill"] for s in data["steps"]} == SKILLS
    steps = skills_from_dict(data).steps
    for raw, step in zip(data["steps"], steps, strict=True):
        assert type(step.params) is PARAMS[raw["skill"]]
        again = step.to_dict()["params"]
        assert again == raw["params"] and list(again) == list(raw["params"])
        assert json.dumps(again) == json.dumps(raw["params"])


def test_the_planner_writes_the_keys_the_dict_parameters_had(cell, graph, tables_dir):
    plan = plan_rubik(Cube.from_moves(SCRAMBLE), cell, QUICK)
    assert plan.ok
    assert all(type(s.params) is PARAMS[s.skill] for s in plan.skills.steps)
    written = plan_to_dict(plan)
    assert _keys(written) == _keys(json.loads(BEFORE.read_text()))
    assert json.loads(json.dumps(written))["steps"][0]["params"] == written["steps"][0]["params"]


def test_each_struct_writes_its_keys():
    g = Grasp("U", 1, 2)
    cases = [
        (LocalizeParams("fixed", (0.1, -0.3, 0.5)), {"camera": "fixed", "cube_position_m": [0.1, -0.3, 0.5]}),
        (LocalizeParams.from_dict({"camera": "fixed"}), {"camera": "fixed"}),
        (ReachParams(g), {"grasp": {"face": "U", "roll": 1, "depth": 2}}),
        (ReachParams(None), {"grasp": None}),
        (GraspParams(g), {"grasp": {"face": "U", "roll": 1, "depth": 2}}),
        (ReleaseParams(), {}),
        (TurnParams("R", 1, Move.R_PRIME), {"face": "R", "quarters": 1, "move": "R'"}),
        (HoldParams("L"), {"face": "L"}),
        (TransferParams(5, "hands"), {"orientation": 5, "place": "hands"}),
    ]
    for params, expected in cases:
        written = params.to_dict()
        assert written == expected and list(written) == list(expected)
        back = params_from_dict(type(params).__name__.removesuffix("Params"), written)
        assert back == params


def test_a_turn_reads_its_move_as_the_cube_packages_move():
    turn = params_from_dict("Turn", {"face": "F", "quarters": -2, "move": "F2"})
    assert isinstance(turn, TurnParams) and turn.move is Move.F2 and turn.move.face == "F"


def test_parameters_that_make_no_struct_stay_as_read():
    assert params_from_dict("Teleport", {"to": "moon"}) == RawParams({"to": "moon"})
    assert params_from_dict("Turn", {"face": "D"}) == RawParams({"face": "D"})
