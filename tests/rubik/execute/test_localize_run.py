"""A run that starts from the cameras: Localize reads the cube and finds it, the plan is made for
what it saw and where, and the plan's own Localize step stops a run whose cube is not as planned.

The simulation's ground truth (the cubies' poses) is read only by the tests and the final report."""

import json

import numpy as np
import pytest

from manipla.cli import main
from manipla.cube import Cube
from manipla.rubik.execute.run import RunStatus, execute
from manipla.rubik.execute.world import CellWorld

SOLVED = Cube.from_moves("").facelets


def _run(capsys, *args) -> tuple[int, dict]:
    code = main(["rubik", "run", *args, "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_the_run_command_reads_the_cube_from_the_cameras_and_reports_what_they_saw(capsys, cell, graph, tables_dir):
    """A solved cube put down off centre: read, found, its plan (Localize only) run and the cube still
    solved. The four-move run from the cameras is test_run's."""
    code, out = _run(capsys, "--scramble", "", "--cube-offset-mm", "6", "-4")
    assert out["seen_facelets"] == SOLVED and out["localize"]["status"] == "ok"  # read from the pixels alone
    seen_at = np.array(out["localize"]["pose"])[:3, 3]
    truth = cell.stand + [0.006, -0.004, 0.0]
    assert np.abs(seen_at - truth).max() < 1e-3
    assert [s["skill"] for s in out["steps"]] == ["Localize"] and out["steps"][0]["status"] == "done"
    assert out["steps"][0]["position_error_mm"] < 1.0 and out["replanned"] == []
    assert code == 0 and out["solved"] and out["final_facelets"] == SOLVED


def test_a_cube_moved_after_planning_stops_the_run_at_localize_before_an_arm_moves(one_move_file, capsys):
    code, out = _run(capsys, "--plan", str(one_move_file), "--cube-offset-mm", "5", "0", "--replans", "0")
    assert code == 1 and out["status"] == "failed" and out["replanned"] == []
    look = out["steps"][0]
    assert look["status"] == "failed" and "5.0 mm from where the plan expects it" in look["detail"]
    assert 4.5 < look["position_error_mm"] < 5.5
    assert all(s["status"] == "not run" for s in out["steps"][1:])
    assert out["final_facelets"] == Cube.from_moves("U").facelets


def test_a_cube_moved_after_planning_is_looked_at_and_planned_for_again_where_it_now_stands(one_move_plan, cell):
    from manipla.rubik.execute.replan import run_replanning
    from manipla.rubik.execute.run import VisionSettings

    world = CellWorld.build(cell, one_move_plan["facelets"], cube_offset=(-0.006, 0.005))
    runs = []

    def run(plan):  # each plan up to its first grasp and a second of lifting
        grasp = next(s for s in plan["steps"] if s["skill"] == "Grasp")
        runs.append(execute(plan, cell, world=world, time_limit=grasp["start"] + grasp["duration"] + 1.0))
        return runs[-1]

    attempts = run_replanning(one_move_plan, cell, world, run, VisionSettings())
    assert len(attempts) == 2 and "has moved" in attempts[0].result.steps[0].detail
    again = attempts[1].plan
    expected = cell.stand + [-0.006, 0.005, 0.0]
    assert np.abs(np.array(again["steps"][0]["params"]["cube_position_m"]) - expected).max() < 1e-3
    first = attempts[1].result.steps
    assert first[0].status == "done" and first[0].values["position_error_mm"] < 1.0
    grasp = next(s for s in first if s.skill == "Grasp")
    assert grasp.status == "done" and grasp.values.get("regrasps", 0) == 0  # at the planned depth at once


def test_a_cube_in_another_state_than_planned_stops_the_run_at_localize(one_move_plan, cell):
    world = CellWorld.build(cell, Cube.from_moves("R").facelets)
    result = execute(one_move_plan, cell, world=world, time_limit=5.0)
    assert result.status is RunStatus.FAILED
    assert "the cameras read " + Cube.from_moves("R").facelets in result.steps[0].detail
    assert result.steps[1].status == "not run"


def test_a_layer_knocked_15_degrees_out_of_line_before_the_look_stops_the_run_at_localize(one_move_plan, cell):
    from manipla.sim import puzzle_cube as pc

    world = CellWorld.build(cell, one_move_plan["facelets"])
    pc.set_layer_turned(world.scene.model, world.scene.data, world.cube, "R", np.radians(15.0))
    result = execute(one_move_plan, cell, world=world, time_limit=5.0)
    assert result.status is RunStatus.FAILED
    assert result.steps[0].detail.startswith("the cameras cannot read the cube (not_found")
    assert result.steps[1].status == "not run" and result.steps[0].values["looks"] == 3


def test_a_cube_the_cameras_cannot_read_with_confidence_is_not_planned_for(capsys, tables_dir):
    code, out = _run(capsys, "--scramble", "U", "--lighting", "dim", "--noise", "60")
    assert code == 1 and out["status"] == "not_localized" and out["solved"] is False
    assert out["localize"]["status"] != "ok" and out["localize"]["looks"] == 3 and out["steps"] == []


@pytest.mark.parametrize(
    "args, says",
    [
        (["--scramble", "U", "--lighting", "moonlight"], "error: lighting: 'moonlight' is not one of"),
        (["--scramble", "U", "--noise", "-1"], "error: noise: -1.0 is not between 0 and 100"),
        (["--scramble", "U", "--cube-offset-mm", "80", "0"], "error: --cube-offset-mm: each within ±50 mm"),
        (["--scramble", "U", "--replans", "-1"], "error: --replans: must be 0 to 10, got -1"),
    ],
)
def test_bad_camera_settings_are_refused_with_a_clear_error(args, says, capsys):
    assert main(["rubik", "run", *args]) == 2
    assert says in capsys.readouterr().err


@pytest.fixture(scope="module")
def one_move_file(one_move_plan, tmp_path_factory):
    path = tmp_path_factory.mktemp("plan") / "u.json"
    path.write_text(json.dumps(one_move_plan))
    return path


@pytest.fixture(scope="module")
def one_move_plan(cell, graph, tables_dir):
    from manipla.rubik.planfile import plan_to_dict
    from manipla.rubik.planner import plan_rubik

    plan = plan_rubik(Cube.from_moves("U"), cell)
    assert plan.ok
    return plan_to_dict(plan)
