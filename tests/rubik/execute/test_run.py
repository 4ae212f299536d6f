"""A plan executed in the simulated cell through the agents: the cube read from the simulation at the end.

The state at the end is the simulation's ground truth (the cubies' poses),
read by the test and by the run's report, never by the controller.
"""

import dataclasses
import json

import mujoco
import numpy as np
import pytest

from manipla.agents.messages import SkillOrder
from manipla.agents.skill_mp import PlanStep, groups
from manipla.cube import Cube
from manipla.sim import puzzle_cube as pc
from manipla.rubik.execute.run import RunStatus, build_system, execute
from manipla.rubik.execute.world import CellWorld
from manipla.rubik.planfile import plan_to_dict
from manipla.rubik.planner import plan_rubik

SOLVED = Cube.from_moves("").facelets


@pytest.fixture(scope="module")
def one_move_plan(cell, graph, tables_dir):
    plan = plan_rubik(Cube.from_moves("U"), cell)
    assert plan.ok
    return plan_to_dict(plan)


class TurnWatch:
    """The test's own view of the simulation (ground truth, which the controller never sees),
    every 5th physics step: each tool's rotation, and the rotation of the cubie nearest to each
    arm's finger (the layer that arm holds)."""

    def __init__(self):
        self.times, self.tools, self.held, self._steps = [], [], [], 0

    def __call__(self, world):
        self._steps += 1
        if self._steps % 5:
            return
        data, model = world.scene.data, world.scene.model
        bodies = np.array([c.body for c in world.cube.cubies])
        self.times.append(world.scene.time)
        self.tools.append(
            [data.site_xmat[world.scene.arm(a.name).tool_site].reshape(3, 3).copy() for a in world.cell.arms]
        )
        held = []
        for arm in world.cell.arms:
            finger = data.xpos[model.body(f"{arm.name}/finger+").id]
            nearest = bodies[np.argmin(np.linalg.norm(data.xpos[bodies] - finger, axis=1))]
            held.append(data.xmat[nearest].reshape(3, 3).copy())
        self.held.append(held)

    def spin_about(self, series, axis_of, start, end) -> float:
        """The largest rotation (deg) about `axis_of(first rotation)` over [start, end] of a series."""
        times = np.asarray(self.times)
        window = np.flatnonzero((times >= start) & (times <= end))
        first = series[window[0]]
        axis = axis_of(first)
        worst = 0.0
        for k in window:
            relative = series[k] @ first.T
            angle = np.degrees(
                np.arctan2(
                    0.5 * (relative[2, 1] - relative[1, 2]) * axis[0]
                    + 0.5 * (relative[0, 2] - relative[2, 0]) * axis[1]
                    + 0.5 * (relative[1, 0] - relative[0, 1]) * axis[2],
                    0.5 * (np.trace(relative) - 1),
                )
            )
            worst = max(worst, abs(angle))
        return worst


# Bounds on the holding side during a turn (deg), about the turning axis: the holding arm is stiff
# there (rz at 120 rad/s) and takes the turning torque (about 0.2 N·m). The held layer is the
# one that must not spin (the core may: turning two layers against one carries it along, as in a
# real cube). Measured on R U R' U': at most 0.10° for the holding tool and 0.22° for the held
# layer; a cube that spun with the turning layer would turn 90°.
HOLD_SPIN_DEG = 2.0


def test_a_four_move_scramble_put_down_off_centre_is_read_found_and_solved_in_the_simulation(cell, graph, tables_dir):
    """From the cameras alone, as `manipla rubik run --scramble "F B U D" --cube-offset-mm 6 -4` does: four
    turns, about 50 s planned."""
    from manipla.rubik.execute.replan import plan_for_seen
    from manipla.rubik.execute.run import VisionSettings

    truth = Cube.from_moves("F B U D").facelets
    world = CellWorld.build(cell, truth, cube_offset=(0.006, -0.004))
    _, seen = VisionSettings().look(world)
    assert seen.accepted and seen.facelets == truth  # read from the pixels alone
    seen_at, put_at = seen.pose[:3, 3], cell.stand + np.array([0.006, -0.004, 0.0])
    assert np.abs(seen_at - put_at).max() < 1e-3
    four_move_plan = plan_for_seen(seen, cell)  # planned for where it was seen
    watch = TurnWatch()
    result = execute(four_move_plan, cell, world=world, observe=watch)
    assert result.steps[0].skill == "Localize" and result.steps[0].values["position_error_mm"] < 1.0
    assert result.final_facelets == SOLVED and result.aligned, result.reason
    assert result.status is RunStatus.SOLVED
    assert all(s.status == "done" for s in result.steps)
    assert [s.skill for s in result.steps] == [s["skill"] for s in four_move_plan["steps"]]
    assert abs(result.sim_time - result.planned_duration) <= 0.1 * result.planned_duration  # the 10 %
    for step in result.steps:
        if step.skill == "Grasp":  # a grasp reports what it felt: fingers on the cube's sides
            gap = float(step.detail.split("holding at ")[1].split(" mm")[0])
            assert abs(gap - cell.cube_size * 1e3) < 3.0
        if step.arm is not None:  # and every step what the wrist and the jaws felt
            assert {"peak_force_N", "peak_torque_Nm", "peak_slip_mm"} <= set(step.values)
    first_grasp = next(s for s in result.steps if s.skill == "Grasp")
    assert first_grasp.values.get("regrasps", 0) == 0  # at the planned depth at once
    holds = [s for s in result.steps if s.skill == "Hold"]
    assert len(holds) == 4
    for hold in holds:
        tool = [rotations[hold.arm] for rotations in watch.tools]
        axis = tool[int(np.searchsorted(watch.times, hold.started))][:, 2]  # the turning axis, as held
        assert watch.spin_about(tool, lambda _: axis, hold.started, hold.ended) < HOLD_SPIN_DEG
        held = [rotations[hold.arm] for rotations in watch.held]
        assert watch.spin_about(held, lambda _: axis, hold.started, hold.ended) < HOLD_SPIN_DEG


def test_a_runs_observer_watches_that_run_only(one_move_plan, cell):
    """A world outlives its runs (a recovery runs several plans on it): each run's observer is
    called every physics step of that run and never after it."""
    world = CellWorld.build(cell, one_move_plan["facelets"])
    seen = []
    execute(one_move_plan, cell, world=world, time_limit=0.1, observe=lambda w: seen.append(w.scene.time))
    during = len(seen)
    assert during == round(world.scene.time / world.scene.timestep) > 0  # every step of the run
    world.scene.step(10 * world.scene.timestep)
    assert len(seen) == during  # none after it


def test_a_grasp_that_closes_on_nothing_stops_the_run_and_names_the_step(one_move_plan, cell):
    broken = json.loads(json.dumps(one_move_plan))
    del broken["steps"][1]  # no Reach: the first Grasp closes at home, on air
    result = execute(broken, cell)
    assert result.status is RunStatus.FAILED
    assert result.reason.startswith("step 1 (Grasp) failed: closed on nothing")
    assert [s.status for s in result.steps[:2]] == ["done", "failed"]
    assert all(s.status == "not run" for s in result.steps[2:])  # nothing after a failure moves
    assert result.final_facelets == one_move_plan["facelets"]  # the cube still on its stand, as it was


def test_a_grasp_with_too_little_friction_is_felt_slipping_and_the_run_stops_naming_it(one_move_plan, cell):
    world = CellWorld.build(cell, one_move_plan["facelets"])
    world.scene.model.pair_friction[:, :2] = 0.02  # jaws on the cube: μ 1.0 → 0.02 (40 N of grip
    # hold 0.8 N of a 0.9 N cube)
    result = execute(one_move_plan, cell, world=world)
    assert result.status is RunStatus.FAILED
    assert result.reason.startswith("step 3 (Transfer) failed: the grasp of step 2 slipped")
    assert result.steps[3].values["peak_slip_mm"] >= 3.0
    assert all(s.status == "not run" for s in result.steps[4:])


def test_a_layer_knocked_15_degrees_out_of_line_is_squeezed_back_by_the_grasp(one_move_plan, cell):
    """Knocked while the arm reaches, after the cameras looked (knocked before, Localize stops the
    run: test_localize_run)."""
    world = CellWorld.build(cell, one_move_plan["facelets"])
    grasp = one_move_plan["steps"][2]
    gripped = grasp["params"]["grasp"]["face"]  # the first grasp's face layer
    knocked = []

    def knock(w):
        if not knocked and w.scene.time > 0.5:  # Localize has ended, the Reach begun
            pc.set_layer_turned(w.scene.model, w.scene.data, w.cube, gripped, np.radians(15.0))
            knocked.append(w.read_cube().misaligned_layers)

    until = grasp["start"] + grasp["duration"] + 2.0  # the grasp and 2 s of lifting
    result = execute(one_move_plan, cell, world=world, time_limit=until, observe=knock)
    assert knocked == [[gripped]]
    assert [s.status for s in result.steps[:3]] == ["done"] * 3
    assert result.aligned and result.final_facelets == one_move_plan["facelets"]  # back in line, unturned


def _cube_in_tool(world, arm: int) -> np.ndarray:
    """Ground truth: the cube's centre in the tool frame of `arm`."""
    data, site = world.scene.data, world.scene.arm(world.cell.arms[arm].name).tool_site
    return data.site_xmat[site].reshape(3, 3).T @ (data.xpos[world.cube.core] - data.site_xpos[site])


def test_an_arm_mounted_3_mm_off_its_calibration_is_felt_by_the_grasp_and_regrasped_to_the_planned_depth(
    one_move_plan, cell
):
    """The grasping arm's base stands 3 mm higher than the cell file says: the cameras see the cube
    where the plan expects it (they are fixed to the cell), but the hand closes 3 mm shallow."""
    grasp = one_move_plan["steps"][2]
    arms = list(cell.arms)
    base = arms[grasp["arm"]].base.copy()
    base[2, 3] += 0.003
    arms[grasp["arm"]] = dataclasses.replace(arms[grasp["arm"]], base=base)
    world = CellWorld.build(dataclasses.replace(cell, arms=tuple(arms)), one_move_plan["facelets"])
    until = grasp["start"] + grasp["duration"] + 1.5  # the grasp, and the lift begun
    result = execute(one_move_plan, cell, world=world, time_limit=until)
    step = result.steps[2]
    assert step.skill == "Grasp" and step.status == "done"
    assert step.values["regrasps"] >= 1 and result.regrasps >= 1  # the first close felt it wrong
    layers = grasp["params"]["grasp"]["depth"]
    planned = cell.gripper.finger_length - layers * cell.cube_size / 3 + cell.gripper.tip_gap + cell.cube_size / 2
    assert abs(_cube_in_tool(world, grasp["arm"])[2] - planned) < 1.5e-3  # held where the plan holds it


def _stiffen(world, frictionloss):
    """Sets every cubie joint's friction (N·m a cubie, one for all or one per joint); returns
    the friction they had."""
    model = world.scene.model
    dofs = [
        model.jnt_dofadr[c.joint] + k
        for c in world.cube.cubies
        for k in range(1 if model.jnt_type[c.joint] == mujoco.mjtJoint.mjJNT_HINGE else 3)
    ]
    before = model.dof_frictionloss[dofs].copy()
    model.dof_frictionloss[dofs] = frictionloss
    return before


def _named_by_where_they_point(facelets: str, turned: np.ndarray) -> str:
    """The facelet string of a cube whose own frame (`facelets`) is turned by the whole-cube
    rotation `turned` in the world, with faces named by where they point, as cameras name them."""
    from manipla.rubik.stickers import read_facelets, sticker_layout

    cubies, normals = sticker_layout()
    seen = read_facelets((cubies / 3 + normals / 6) @ turned.T, normals @ turned.T, list(facelets), np.zeros(3), 1.0)

    def key(v):
        return tuple(np.rint(v).astype(int))

    where = {key(normals[9 * f + 4]): "URFDLB"[f] for f in range(6)}
    renamed = {"URFDLB"[f]: where[key(turned @ normals[9 * f + 4])] for f in range(6)}
    return "".join(renamed[c] for c in seen)


def test_a_layer_too_stiff_to_turn_stops_the_turn_with_the_cube_held_then_it_is_put_down_read_and_solved(
    one_move_plan, cell
):
    """The layer is too stiff to turn (0.25 N·m a cubie: a layer of 8 needs 2 N·m, twice the
    limit) through the turn and its retry; it frees once the run has stopped (grit that a
    put-down shakes loose). The reaction: the cube goes back on its stand, the cameras read it,
    and the plan made for what they read solves it."""
    from manipla.rubik.execute.replan import run_replanning
    from manipla.rubik.execute.run import VisionSettings

    world = CellWorld.build(cell, one_move_plan["facelets"])
    loose = _stiffen(world, 0.25)
    runs, truths = [], []

    def run(plan):
        runs.append(execute(plan, cell, world=world))
        if len(runs) == 1:
            states = [world.grippers[k].read(world.scene.data) for k in range(2)]
            assert all(abs(g.gap - cell.cube_size) < 3e-3 for g in states)  # both still hold the cube
            _stiffen(world, loose)
        if len(runs) == 2:  # the cube as it stands after the put-down (the test's truth)
            truths.append((world.read_cube(), np.rint(world.cube_pose()[:3, :3])))
        return runs[-1]

    attempts = run_replanning(one_move_plan, cell, world, run, VisionSettings())
    jammed, put_down, solved = (a.result for a in attempts)
    turn = next(s for s in jammed.steps if s.skill == "Turn")
    assert jammed.status is RunStatus.FAILED
    assert jammed.reason.startswith(f"step {turn.index} (Turn) failed: the layer jammed")
    assert "again, backed off and retried" in jammed.reason and turn.values["jam_retries"] == 1
    assert turn.values["peak_torque_Nm"] >= 1.0
    partner = next(s for s in jammed.steps if s.skill == "Hold")
    assert partner.status == "interrupted"
    assert all(s.status == "not run" for s in jammed.steps[partner.index + 1 :])
    assert attempts[1].why.startswith("put the cube back on its stand after: step")
    assert [s.skill for s in put_down.steps][-2:] == ["Release", "Reach"]
    assert all(s.status == "done" for s in put_down.steps)
    reading, turned = truths[0]
    assert reading.aligned
    assert attempts[2].plan["facelets"] == _named_by_where_they_point(
        reading.facelets, turned
    )  # planned for it as it is
    assert solved.steps[0].skill == "Localize" and solved.steps[0].status == "done"
    assert solved.status is RunStatus.SOLVED and world.read_cube().facelets == SOLVED


def test_a_turn_that_jams_once_is_backed_off_and_turned_again(one_move_plan, cell):
    """The layer is stiff (as above) until the turn has jammed: then it frees, as grit that comes
    loose would. The ECP backs the wrist off to where the turn began and turns again."""
    from manipla.sim import wrist_wrench

    world = CellWorld.build(cell, one_move_plan["facelets"])
    model = world.scene.model
    free = _stiffen(world, 0.25)
    turn_plan = next(s for s in one_move_plan["steps"] if s["skill"] == "Turn")
    turner = world.scene.arm(cell.arms[turn_plan["arm"]].name)
    jammed_at = []

    def grit(w):
        data = w.scene.data
        if not jammed_at and abs(wrist_wrench(model, data, turner)[5]) > 1.0:
            jammed_at.append(data.time)
        if jammed_at and data.time > jammed_at[0] + 0.05:
            _stiffen(w, free)  # loose now

    until = turn_plan["start"] + 2 * turn_plan["duration"] + 2.0  # a jam early on, the back-off, the turn again
    result = execute(one_move_plan, cell, world=world, time_limit=until, observe=grit)
    turn = next(s for s in result.steps if s.skill == "Turn")
    assert jammed_at and turn.status == "done", (turn.status, turn.detail)
    assert turn.values["jam_retries"] == 1
    reading = world.read_cube()
    assert reading.facelets == SOLVED and reading.aligned  # the one move, turned at the second try


def _reaching_system(plan, cell):
    """The system 3 s into the plan: its first Reach under way (1 s Localize, then 3.2 s of Reach)."""
    system, world = build_system(plan, cell)
    system.start()
    system.run(3.0)
    arm = plan["steps"][1]["arm"]
    assert system.agents[f"ecp_{cell.arms[arm].name}"].current.name == "move"
    return system, world, arm


def _joints(world, cell, arm):
    return world.scene.data.qpos[world.scene.arm(cell.arms[arm].name).qpos].copy()


@pytest.mark.parametrize("killed, watcher, safe", [("mp", "ecp", "orphaned"), ("ecp", "edp", "stopped")])
def test_an_arm_whose_mp_or_ecp_dies_mid_reach_holds_where_it_stands_by_itself(
    one_move_plan, cell, killed, watcher, safe
):
    system, world, arm = _reaching_system(one_move_plan, cell)
    name = cell.arms[arm].name
    moving = _joints(world, cell, arm)
    system.kill("mp" if killed == "mp" else f"ecp_{name}")
    system.run(0.3)  # the watch deadline is 0.2 s
    assert system.agents[f"{watcher}_{name}"].current.name == safe
    held = _joints(world, cell, arm)
    assert np.abs(held - moving).max() > 1e-3  # it was moving when its peer died
    system.run(1.0)
    assert np.abs(_joints(world, cell, arm) - held).max() < 1e-3  # and now it holds
    system.stop()


def _step(arm, start, duration, skill="Reach"):
    return PlanStep(SkillOrder(0, skill), arm, start, duration)


def test_the_mp_runs_overlapping_steps_of_different_arms_together_and_the_rest_in_order():
    steps = [
        _step(None, 0, 1, "Localize"),
        _step(1, 1, 3),
        _step(1, 4, 0.4, "Grasp"),
        _step(1, 4.4, 1.8, "Turn"),
        _step(0, 4.4, 1.8, "Hold"),
        _step(0, 6.2, 0.3, "Release"),
        _step(1, 6.2, 2.0),
        _step(0, 6.5, 1.0),
        _step(0, 7.5, 1.82),
        _step(1, 9.319999, 2.4),
    ]  # meet, as times rounded to the µs say
    assert groups(steps) == [[0], [1], [2], [3, 4], [5, 6], [7], [8], [9]]


def test_the_run_command_prints_one_json_object_and_fails_when_the_cube_is_not_solved(one_move_plan, tmp_path, capsys):
    from manipla.cli import main

    broken = json.loads(json.dumps(one_move_plan))
    del broken["steps"][1]
    path = tmp_path / "broken.json"
    path.write_text(json.dumps(broken))
    assert main(["rubik", "run", "--plan", str(path), "--json", "--replans", "0"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["solved"] is False and out["status"] == "failed" and len(out["final_facelets"]) == 54
    assert out["steps"][1]["status"] == "failed" and out["steps"][1]["skill"] == "Grasp"


@pytest.mark.parametrize(
    "args, says",
    [
        (["--plan", "no-such-plan.json"], "error: plan file not found: no-such-plan.json"),
        (["--scramble", "R U X"], "error: move 3 'X' is not a face turn"),
        (
            ["--scramble", "U", "--transport", "zenoh", "--time-scale", "0"],
            "error: --time-scale: must be in (0, 1], got 0",
        ),
        (["--scramble", "U", "--transport", "zenoh", "--video", "run.gif"], "error: --video: a run over Zenoh is not"),
    ],
)
def test_bad_run_input_is_refused_with_a_clear_error(args, says, capsys):
    from manipla.cli import main

    assert main(["rubik", "run", *args]) == 2
    assert says in capsys.readouterr().err


@pytest.mark.wall_clock
def test_the_same_plan_executed_over_zenoh_with_each_ecp_in_its_own_process_solves_the_cube(
    one_move_plan, cell, tmp_path
):
    """The MP and the EDPs in this process, each arm's ECP in a child process: every order, report
    and arm state between them crosses Zenoh on loopback, and the cube ends solved as in-process
    (test_a_four_move_scramble…; the one-move run in-process: test_the_run_command… and above)."""
    from manipla.rubik.execute.zenoh_run import execute_over_zenoh

    result = execute_over_zenoh(one_move_plan, cell, tmp_path, time_scale=0.75)
    assert result.final_facelets == SOLVED and result.aligned, result.reason
    assert result.status is RunStatus.SOLVED
    assert [s.skill for s in result.steps] == [s["skill"] for s in one_move_plan["steps"]]
    assert all(s.status == "done" and s.started is not None and s.started >= 0 for s in result.steps)
    for arm in cell.arms:  # the ECPs ran in processes of their own, each with its log
        entries = [json.loads(line) for line in (tmp_path / f"arm_{arm.name}.jsonl").read_text().splitlines()]
        assert any(e.get("kind") == "runner" and e.get("agents") == [f"ecp_{arm.name}"] for e in entries)
