"""A plan executed in the simulated cell through the agents: the cube read from the simulation at the end.

The state at the end is the simulation's ground truth (the cubies' poses),
read by the test and by the run's report, never by the controller.
"""

import json

import pytest

from manipla.agents.messages import SkillOrder
from manipla.agents.skill_mp import PlanStep, groups
from manipla.cube import Cube
from manipla.rubik.execute.run import RunStatus, execute
from manipla.rubik.planfile import plan_to_dict
from manipla.rubik.planner import plan_rubik

SOLVED = Cube.from_moves("").facelets


@pytest.fixture(scope="module")
def one_move_plan(cell, graph, tables_dir):
    plan = plan_rubik(Cube.from_moves("U"), cell)
    assert plan.ok
    return plan_to_dict(plan)


def test_one_quarter_turn_executed_in_the_simulation_solves_the_cube(one_move_plan, cell):
    result = execute(one_move_plan, cell)
    assert result.final_facelets == SOLVED and result.aligned, result.reason
    assert result.status is RunStatus.SOLVED
    assert all(s.status == "done" for s in result.steps)
    assert [s.skill for s in result.steps] == [s["skill"] for s in one_move_plan["steps"]]
    assert abs(result.sim_time - result.planned_duration) <= 0.1 * result.planned_duration   # the 10 %
    for step in result.steps:
        if step.skill == "Grasp":      # a grasp reports what it felt: fingers on the cube's sides
            gap = float(step.detail.split("holding at ")[1].split(" mm")[0])
            assert abs(gap - cell.cube_size * 1e3) < 3.0


def test_a_grasp_that_closes_on_nothing_stops_the_run_and_names_the_step(one_move_plan, cell):
    broken = json.loads(json.dumps(one_move_plan))
    del broken["steps"][1]                       # no Reach: the first Grasp closes at home, on air
    result = execute(broken, cell)
    assert result.status is RunStatus.FAILED
    assert result.reason.startswith("step 1 (Grasp) failed: closed on nothing")
    assert [s.status for s in result.steps[:2]] == ["done", "failed"]
    assert all(s.status == "not run" for s in result.steps[2:])      # nothing after a failure moves
    assert result.final_facelets == one_move_plan["facelets"]        # the cube still on its stand, as it was


def _step(arm, start, duration, skill="Reach"):
    return PlanStep(SkillOrder(0, skill), arm, start, duration)


def test_the_mp_runs_overlapping_steps_of_different_arms_together_and_the_rest_in_order():
    steps = [_step(None, 0, 1, "Localize"), _step(1, 1, 3), _step(1, 4, 0.4, "Grasp"),
             _step(1, 4.4, 1.8, "Turn"), _step(0, 4.4, 1.8, "Hold"), _step(0, 6.2, 0.3, "Release"),
             _step(1, 6.2, 2.0), _step(0, 6.5, 1.0)]
    assert groups(steps) == [[0], [1], [2], [3, 4], [5, 6], [7]]


def test_the_run_command_prints_one_json_object_and_fails_when_the_cube_is_not_solved(one_move_plan, tmp_path, capsys):
    from manipla.cli import main

    broken = json.loads(json.dumps(one_move_plan))
    del broken["steps"][1]
    path = tmp_path / "broken.json"
    path.write_text(json.dumps(broken))
    assert main(["rubik", "run", "--plan", str(path), "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["solved"] is False and out["status"] == "failed" and len(out["final_facelets"]) == 54
    assert out["steps"][1]["status"] == "failed" and out["steps"][1]["skill"] == "Grasp"


@pytest.mark.parametrize("args, says", [
    (["--plan", "no-such-plan.json"], "error: plan file not found: no-such-plan.json"),
    (["--scramble", "R U X"], "error: move 3 'X' is not a face turn"),
])
def test_bad_run_input_is_refused_with_a_clear_error(args, says, capsys):
    from manipla.cli import main

    assert main(["rubik", "run", *args]) == 2
    assert says in capsys.readouterr().err
