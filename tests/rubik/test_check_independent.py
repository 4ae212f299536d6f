"""The checker's independent layers (timing rules, the sticker geometry replay) on a produced plan and on
broken copies of it: each copy is rejected by the layer that can see the fault, naming the step and why.
The dense collision layer is left out (it has its own tests in test_planner.py)."""

import copy
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from manipla.cube import Cube
from manipla.rubik.check import check_plan
from manipla.rubik.planfile import plan_cell, plan_to_dict
from manipla.rubik.planner import plan_rubik
from manipla.rubik.stickers import _Cube, arm_kinematics, read_facelets, replay_geometry


@pytest.fixture(scope="module")
def plan(cell, graph, tables_dir):
    plan = plan_rubik(Cube.from_moves("R U"), cell)
    assert plan.ok
    return plan_to_dict(plan)


def _check(data, cell):
    return check_plan(data, cell, dense=False)


def _index(data, skill, after=-1, arm=None):
    """The first step of `skill` (of `arm`, if given) after index `after`."""
    return next(
        i for i, s in enumerate(data["steps"]) if i > after and s["skill"] == skill and (arm is None or s["arm"] == arm)
    )


def _found(report, layer, step, *words):
    """Whether `layer` reported `step` (None: the end) with a reason containing every word."""
    return any(v.layer == layer and v.step == step and all(w in v.reason for w in words) for v in report.findings)


def _limits(cell, arm):
    """Velocity and acceleration limits as written in the arm's robot file (read here with ElementTree)."""
    numeric = {
        n.get("name"): np.array(n.get("data").split(), float)
        for n in ET.parse(cell.arms[arm].robot_file).getroot().iter("numeric")
    }
    return numeric["velocity_limit"], numeric["acceleration_limit"]


def _least_time(path, v, a):
    """Rest-to-rest trapezoid per straight leg, the slowest joint's (legs here have no collinear neighbours)."""
    total = 0.0
    for dq in np.abs(np.diff(np.asarray(path), axis=0)):
        t = [d / vj + vj / aj if d >= vj * vj / aj else 2 * math.sqrt(d / aj) for d, vj, aj in zip(dq, v, a)]
        total += max(t)
    return total


def test_the_produced_plan_passes_every_layer_and_its_geometry_solves_the_cube(plan, cell):
    report = _check(plan, cell)
    assert report.ok and report.findings == [], report.violations
    assert report.layers == {
        "symbolic": "passed",
        "timing": "passed",
        "geometry": "passed",
        "dense": "skipped (not asked for)",
    }
    assert report.solved and report.symbolic_solved
    c = plan_cell(plan, cell)
    geometry = replay_geometry(plan, c, c.stand)
    final = geometry.final_facelets  # read in the world's axes: the cube may stand turned
    assert all(len(set(final[k : k + 9])) == 1 for k in range(0, 54, 9)) and sorted(final) == sorted(Cube().facelets)
    labelled = [
        (i, s["params"]["face"], s["params"]["quarters"]) for i, s in enumerate(plan["steps"]) if s["skill"] == "Turn"
    ]
    assert [t[:3] for t in geometry.turns] == labelled  # the turns the paths make are the ones labelled


def test_the_sticker_model_turns_layers_as_the_solver_names_its_moves():
    """A quarter turn of a layer about its outward normal (clockwise seen from outside: −90°) is the
    solver's move of that face, for all 18 moves, from a scrambled cube."""
    normals = {"U": (0, 0, 1), "R": (1, 0, 0), "F": (0, -1, 0), "D": (0, 0, -1), "L": (-1, 0, 0), "B": (0, 1, 0)}
    start = Cube.from_moves("R U F' D2 L B'")
    for face, n in normals.items():
        n = np.array(n, float)
        for suffix, angle in (("", -math.pi / 2), ("2", math.pi), ("'", math.pi / 2)):
            K = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
            D = np.eye(4)
            D[:3, :3] = np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K
            cube = _Cube(start.facelets, np.zeros(3), 0.057)
            cube.move(D, cube.layer_of(n) == 1)
            assert (
                read_facelets(cube.points, cube.normals, cube.colours, np.zeros(3), 0.057)
                == start.apply(face + suffix).facelets
            ), face + suffix


def test_the_geometry_uses_mujoco_kinematics_that_agree_with_the_planners(cell):
    """Two implementations of the same robot files: MuJoCo (the checker's) and Pinocchio (the planner's)."""
    rng = np.random.default_rng(3)
    for k, fk in enumerate(arm_kinematics(cell)):
        arm = cell.arms[k]
        assert np.allclose(fk.lower, arm.robot.limits.lower) and np.allclose(fk.upper, arm.robot.limits.upper)
        for _ in range(5):
            q = rng.uniform(arm.robot.limits.lower, arm.robot.limits.upper)
            assert np.abs(fk.tool(q) - arm.base @ arm.robot.kinematics().tool_pose(q)).max() < 1e-12


def test_a_turn_without_its_partner_hold_is_rejected(plan, cell):
    data = copy.deepcopy(plan)
    t = _index(data, "Turn")
    h = _index(data, "Hold")
    assert data["steps"][h]["arm"] != data["steps"][t]["arm"] and h > t
    del data["steps"][h]
    report = _check(data, cell)
    assert _found(report, "timing", t, "no compliant hold", f"partner arm {1 - data['steps'][t]['arm']}")
    assert not report.ok


def test_a_quarter_turn_in_one_millisecond_is_rejected(plan, cell):
    data = copy.deepcopy(plan)
    t = _index(data, "Turn")
    data["steps"][t]["duration"] = 0.001
    report = _check(data, cell)
    assert _found(report, "timing", t, "wrist rolls 90.0°", "the step has 0.001 s")


def test_an_arm_that_leaves_mid_turn_is_rejected(plan, cell):
    """The partner's next Reach starts half-way through the turn, while its grip is still closed."""
    data = copy.deepcopy(plan)
    t = _index(data, "Turn")
    turn = data["steps"][t]
    partner = 1 - turn["arm"]
    r = _index(data, "Reach", after=t, arm=partner)
    data["steps"][r]["start"] = turn["start"] + turn["duration"] / 2
    report = _check(data, cell)
    assert _found(report, "timing", r, f"arm {partner} moves", f"during the turn of step {t}")
    assert _found(report, "geometry", r, "torn apart")  # in time order, it pulls on a cube both arms hold
    assert not report.solved


def test_a_turn_label_flipped_with_its_path_unchanged_is_rejected(plan, cell):
    data = copy.deepcopy(plan)
    t = _index(data, "Turn")
    turn = data["steps"][t]
    turn["params"]["quarters"] = -turn["params"]["quarters"]
    report = _check(data, cell)
    face = turn["params"]["face"]
    assert _found(
        report,
        "geometry",
        t,
        f"label says face {face} by {turn['params']['quarters']:+d}",
        f"turns face {face} by {-turn['params']['quarters']:+d}",
    )
    assert report.solved  # the paths still solve it ...
    assert not report.symbolic_solved  # ... the labels do not
    assert not report.ok


def test_a_reversed_path_is_rejected(plan, cell):
    data = copy.deepcopy(plan)
    r = _index(data, "Reach")
    data["steps"][r]["path"] = data["steps"][r]["path"][::-1]
    report = _check(data, cell)
    arm = data["steps"][r]["arm"]
    assert _found(report, "geometry", r, "path starts", f"from where arm {arm} is")
    assert _found(report, "geometry", r + 1, "closes its gripper on no layer")  # it ends back where it began


def test_a_wrong_initial_state_is_rejected(plan, cell):
    data = copy.deepcopy(plan)
    data["facelets"] = Cube.from_moves("R U F").facelets
    report = _check(data, cell)
    assert _found(report, "geometry", None, "not solved")
    assert _found(report, "symbolic", None, "unsolved")
    assert not report.solved


def test_a_deleted_grasp_is_rejected(plan, cell):
    data = copy.deepcopy(plan)
    g = _index(data, "Grasp")
    assert data["steps"][g + 1]["skill"] == "Transfer"
    arm = data["steps"][g]["arm"]
    del data["steps"][g]
    report = _check(data, cell)
    assert _found(report, "geometry", g, f"arm {arm} holds nothing", "the cube stays where it is")
    assert _found(report, "symbolic", g, "holds nothing to transfer")
    assert not report.solved


def test_a_perturbed_transfer_path_is_rejected(plan, cell):
    data = copy.deepcopy(plan)
    x = _index(data, "Transfer")
    data["steps"][x]["path"][-1][0] += 0.01  # the waist, at the end: the cube lands ~1 cm away
    report = _check(data, cell)
    assert _found(report, "geometry", x, "mm from the handling point")
    g = _index(data, "Grasp", after=x)
    assert _found(report, "geometry", g, "closes its gripper on no layer", "off every face normal")  # turned too
    assert _found(report, "geometry", g + 1, "lets go of the cube with no other grip on it", "it falls")


def test_two_overlapping_steps_of_one_arm_are_rejected(plan, cell):
    data = copy.deepcopy(plan)
    release = _index(data, "Release")
    arm = data["steps"][release]["arm"]
    r = _index(data, "Reach", after=release, arm=arm)
    assert r == release + 1
    data["steps"][r]["start"] = data["steps"][release]["start"]  # it leaves while the jaws still open
    report = _check(data, cell)
    assert _found(report, "timing", r, f"while its step {release} (Release) runs until")


def test_a_motion_too_fast_for_the_joint_limits_is_rejected_and_the_bound_is_the_trapezoid(plan, cell):
    """The least time, worked out here from the robot file's numbers, divides rejected from accepted."""
    r = _index(plan, "Reach", arm=0)
    step = plan["steps"][r]
    least = _least_time(step["path"], *_limits(cell, step["arm"]))
    assert least < step["duration"]
    for factor, rejected in ((0.5, True), (0.99, True), (1.01, False)):
        data = copy.deepcopy(plan)
        data["steps"][r]["duration"] = round(factor * least, 6)
        report = _check(data, cell)
        assert _found(report, "timing", r, "needs at least", "velocity and acceleration limits") == rejected, factor
        assert report.ok != rejected


def test_a_plan_whose_labels_say_solved_but_whose_turn_rolls_the_wrong_way_is_unsolved(plan, cell):
    """The last turn's wrist rolls the other way (the arm's next path starts where it then is): every
    label still adds up to a solved cube, the stickers do not."""
    data = copy.deepcopy(plan)
    t = max(i for i, s in enumerate(data["steps"]) if s["skill"] == "Turn")
    turn = data["steps"][t]
    start = turn["path"][0][-1]
    for q in turn["path"]:
        q[-1] = 2 * start - q[-1]
    nxt = next(i for i, s in enumerate(data["steps"]) if i > t and s["arm"] == turn["arm"] and s.get("path"))
    data["steps"][nxt]["path"][0] = list(turn["path"][-1])
    report = _check(data, cell)
    assert report.symbolic_solved and not report.of("symbolic")
    assert not report.solved
    assert _found(report, "geometry", None, "not solved")
    assert _found(report, "geometry", t, "geometry turns face")
    assert not any(v.layer == "geometry" and "starts" in v.reason for v in report.findings)


def test_half_turns_and_turns_by_the_two_layer_grip_are_judged_by_what_the_paths_turn(cell, graph, tables_dir):
    """R2 U: the two-layer grip rolls for the half turn (turning the same face and the whole cube), the
    face's own grip for the quarter; the geometry finds the faces and quarters the labels name."""
    data = plan_to_dict(plan_rubik(Cube.from_moves("R2 U"), cell))
    report = _check(data, cell)
    assert report.ok, report.violations
    c = plan_cell(data, cell)
    turns = replay_geometry(data, c, c.stand).turns
    labelled = [
        (i, s["params"]["face"], s["params"]["quarters"]) for i, s in enumerate(data["steps"]) if s["skill"] == "Turn"
    ]
    assert [t[:3] for t in turns] == labelled
    assert {t[3] for t in turns} == {1, 2} and any(abs(t[2]) == 2 for t in turns)
