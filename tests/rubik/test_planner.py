import copy

import numpy as np
import pytest

from manipla.cube import Cube, moves
from manipla.rubik.cell import cell_from_dict, SHIPPED
from manipla.rubik.check import check_plan
from manipla.rubik.planfile import plan_to_dict
from manipla.rubik.planner import RubikOptions, plan_rubik


@pytest.fixture(scope="module")
def short_plan(cell, graph, tables_dir):
    """A three-move plan for the checker's mutation tests: the checker's work grows with the plan,
    and each mutation needs only one step of a kind (the full plans pass the dense check above)."""
    plan = plan_rubik(Cube.from_moves("R U F'"), cell)
    assert plan.ok
    return plan_to_dict(plan)


def test_plans_succeed_and_their_turns_solve_the_cube(plans):
    for seed, plan in plans.items():
        assert plan.status == "success", plan.reason
        turns = [s.params.move for s in plan.skills.steps if s.skill == "Turn"]
        assert tuple(turns) == plan.chosen.moves
        assert Cube.random(seed).apply(turns).is_solved


def test_the_execution_aware_choice_is_no_worse_than_the_fixed_policy(plans):
    for plan in plans.values():
        assert plan.chosen.seconds <= plan.fixed_policy.seconds + 1e-9
        assert len(plan.chosen.moves) <= len(plan.shortest.moves) + 1


def test_realised_durations_follow_the_estimate(plans):
    """The realised plan is timed by the same model on the planned paths: it
    differs from the estimate only by the put-back at the end and by detours
    (each estimated at DETOUR_S, then planned with OMPL: shorter or longer)."""
    from manipla.rubik.graph import DETOUR_S

    for plan in plans.values():
        detours = plan.stats["motions"]["planned"]
        assert plan.chosen.seconds - DETOUR_S * detours <= plan.skills.duration <= plan.chosen.seconds + 40


def test_turns_stay_within_the_wrist_roll_limits_and_hold_runs_in_parallel(plans, cell):
    plan = next(iter(plans.values()))
    for i, step in enumerate(plan.skills.steps):
        if step.skill == "Turn":
            lim = cell.arms[step.arm].robot.limits
            assert np.all(step.path[:, -1] >= lim.lower[-1] - 1e-9) and np.all(step.path[:, -1] <= lim.upper[-1] + 1e-9)
            partner = plan.skills.steps[i + 1]
            assert partner.skill == "Hold" and partner.arm != step.arm and partner.start == step.start
    assert len(plan.skills.branches()) == sum(s.skill == "Turn" for s in plan.skills.steps)


def test_a_plan_passes_the_independent_dense_check(plans, cell):
    data = plan_to_dict(plans[11])
    report = check_plan(data, cell, resolution=0.04)  # half the default density: make test's time
    assert report.ok, report.violations[:5]
    assert report.min_clearance >= 0 and report.samples > 1000
    assert report.max_turn_closure < 1e-8  # every turn, as a closed chain with the layer as a passive joint


def test_the_checker_catches_a_path_into_the_table(short_plan, cell):
    data = copy.deepcopy(short_plan)
    step = next(s for s in data["steps"] if s["skill"] == "Reach" and s["path"] is not None and len(s["path"]) > 2)
    step["path"][1] = [0.0, 0.6, -0.7, 0.0, 0.0, 0.0]  # shoulder and elbow folded down towards the table
    report = check_plan(data, cell, resolution=0.05)
    assert any("collision" in v for v in report.violations)


def test_the_checker_catches_a_turn_the_wrong_way(short_plan, cell):
    data = copy.deepcopy(short_plan)
    k, turn = next(
        (k, s) for k, s in enumerate(data["steps"]) if s["skill"] == "Turn" and "2" not in s["params"]["move"]
    )
    start = turn["path"][0][-1]
    for q in turn["path"]:
        q[-1] = 2 * start - q[-1]  # the wrist rolls the other way
    report = check_plan(data, cell, resolution=0.05)
    assert any(v.startswith(f"dense: step {k} (Turn)") and "away from grasp" in v for v in report.violations)
    assert any(v.startswith(f"dense: step {k} (Turn)") and "closed chain opens" in v for v in report.violations)


def test_the_graph_and_the_symbolic_domain_agree_on_every_turn(graph):
    """The planner's turn bookkeeping (graph.turn) against the domain's rules."""
    from manipla.rubik.domain import SKILLS, CubeWorld
    from manipla.rubik.orientation import ROTATIONS
    from manipla.rubik.params import TurnParams

    g, _ = graph
    for node in range(0, len(g.nodes), 7):
        for face in "URFDLB":
            holder = g.ready_for(node, face)
            if holder is None:
                continue
            for turner in (0, 1):
                for quarters in (-1, 1, 2):
                    result = g.turn(node, face, quarters, turner)
                    if result is None:
                        continue
                    r, a, b = g.nodes[node]
                    world = CubeWorld(Cube().facelets, orientation=r, place="hands", holds=g.grasps(node))
                    after = SKILLS["Turn"].apply(world, turner, TurnParams(face, quarters))
                    r2 = g.nodes[result[0]][0]
                    assert np.array_equal(ROTATIONS[after.orientation], ROTATIONS[r2])
                    assert after.holds == g.grasps(result[0])


def test_the_checker_catches_joint_limit_and_turn_violations(short_plan, cell):
    data = copy.deepcopy(short_plan)
    turn = next(s for s in data["steps"] if s["skill"] == "Turn")
    turn["path"][-1][0] += 0.3  # a turn that also swings the waist
    report = check_plan(data, cell, resolution=0.05)
    assert any("other than the wrist roll" in v for v in report.violations)
    data = copy.deepcopy(short_plan)
    reach = next(s for s in data["steps"] if s["skill"] == "Reach" and s["path"] is not None)
    reach["path"][-1][1] = 3.0  # shoulder beyond 150°
    report = check_plan(data, cell, resolution=0.05)
    assert any("joint limits" in v for v in report.violations)


def test_a_solved_cube_needs_only_a_look(cell):
    plan = plan_rubik(Cube(), cell)
    assert plan.status == "solved_already" and [s.skill for s in plan.skills.steps] == ["Localize"]


def test_the_fixed_policy_keeps_its_roles_and_the_first_solution(cell, tables_dir):
    from manipla.cube import solve

    plan = plan_rubik(Cube.random(5), cell, RubikOptions(policy="fixed"))
    assert plan.status == "success"
    assert plan.chosen.moves == tuple(solve(Cube.random(5), max_length=None, threads=1).moves)
    turns = [s for s in plan.skills.steps if s.skill == "Turn"]
    assert {s.arm for s in turns} == {1}
    assert all(s.params.quarters == -2 for s in turns if s.params.move.endswith("2"))


@pytest.mark.parametrize(
    "options, message",
    [
        (dict(policy="fastest"), "policy"),
        (dict(length_budget=9), "length_budget"),
        (dict(solver_time=0), "solver_time"),
        (dict(variants=0), "variants"),
        (dict(optimal_time=-1), "optimal_time"),
    ],
)
def test_bad_options_are_rejected(options, message):
    with pytest.raises(ValueError, match=message):
        RubikOptions(**options)


def test_a_non_cube_is_rejected(cell):
    with pytest.raises(TypeError, match="Cube"):
        plan_rubik("UUU", cell)


def _edited_cell(edit, tmp_path):
    import yaml

    data = yaml.safe_load(SHIPPED.read_text())
    edit(data)
    return cell_from_dict(data)


def test_a_cube_out_of_reach_is_reported_with_the_cause(tmp_path, tables_dir):
    cell = _edited_cell(lambda d: d["cube"].__setitem__("stand_m", [0, -2.5, 0.5285]), tmp_path)
    plan = plan_rubik(Cube.random(1), cell)  # the stand is not part of the cached graph
    assert plan.status == "infeasible" and "reach the cube on its stand" in plan.reason


def test_an_unreachable_cell_layout_is_reported_with_the_cause(tmp_path, tables_dir):
    def apart(d):
        d["arms"][0]["base"]["xyz_m"] = [-3.0, 0, 0]

    plan = plan_rubik(Cube.random(1), _edited_cell(apart, tmp_path), cache=tmp_path)
    assert plan.status == "infeasible" and "cannot hold the cube together" in plan.reason
    assert "arm 0 (left) reaches at most 2.08 m from its base, and the handling point is 3.13 m away" in plan.reason


def test_a_transit_with_no_path_makes_the_planner_realise_the_next_cheapest_candidate(
    cell, graph, tables_dir, monkeypatch
):
    """RRTConnect's time is bounded, so a transit can come back without a path; the planner then
    realises the next candidate (its regrasps differ) and says how many it tried."""
    from manipla.rubik import choice, planner
    from manipla.rubik.motion import MotionError

    real, calls = planner.Expansion.run, []

    def first_fails(self, *args):
        calls.append(args[0])
        if len(calls) == 1:
            raise MotionError("arm 1: no collision-free path found in 1.0 s")
        return real(self, *args)

    monkeypatch.setattr(planner.Expansion, "run", first_fails)
    # two solutions of R U, so that there is a next one whatever the solver finds in its time
    monkeypatch.setattr(choice, "_candidates", lambda *_: ([moves.parse("U' R'"), moves.parse("U2 U R'")], None))
    plan = plan_rubik(Cube.from_moves("R U"), cell)
    assert plan.ok and plan.stats["motion_candidates"] == 2  # ok: its replay solved the cube
    assert calls[0].cost <= calls[1].cost and calls[0] != calls[1]
    assert plan.chosen.seconds == pytest.approx(calls[1].cost)

    def always_fails(self, *args):
        raise MotionError("arm 1: no collision-free path found in 1.0 s")

    monkeypatch.setattr(planner.Expansion, "run", always_fails)
    failed = plan_rubik(Cube.from_moves("R U"), cell)
    tried = failed.stats["motion_candidates"]
    assert failed.status == "motion_failed" and failed.reason.startswith("arm 1: no collision-free path")
    assert tried == 2 and "in each of the 2 cheapest candidates" in failed.reason


def test_a_plan_for_a_cube_off_the_stand_centre_grasps_it_there_and_the_checker_judges_it_there(
    cell, graph, tables_dir
):
    at = cell.stand + np.array([0.008, -0.005, 0.0])  # where Localize found it
    data = plan_to_dict(plan_rubik(Cube.from_moves("R"), cell, cube_position=at))
    assert data["steps"][0]["skill"] == "Localize"
    assert data["steps"][0]["params"]["cube_position_m"] == pytest.approx(at.tolist())
    assert check_plan(data, cell, resolution=0.05).ok
    claimed = copy.deepcopy(data)  # the same paths, said to be for the stand's centre
    claimed["steps"][0]["params"]["cube_position_m"] = cell.stand.tolist()
    violations = check_plan(claimed, cell, resolution=0.05).violations
    assert any(v.startswith("dense: step 2 (Grasp)") and "away from grasp" in v for v in violations)
