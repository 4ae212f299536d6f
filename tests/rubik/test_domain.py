"""The symbolic checker: it accepts a real plan and rejects hand-broken ones."""

import copy

import pytest

from manipla.cube import Cube
from manipla.skills import PlanViolation, SkillStep, position, replay
from manipla.rubik.domain import SKILLS, CubeWorld
from manipla.rubik.grasps import Grasp
from manipla.rubik.params import params_from_dict


def _step(skill, arm, **params):
    for k, v in params.items():
        if isinstance(v, Grasp):
            params[k] = {"face": v.face, "roll": v.roll, "depth": v.depth}
    return SkillStep(skill, arm, params_from_dict(skill, params), position())


def _two_hand_hold():
    """Localize, pick by the U face (arm 1), move to the hands, arm 0 grips D one layer deep."""
    return [
        _step("Localize", None),
        _step("Reach", 1, grasp=Grasp("U", 0, 2)),
        _step("Grasp", 1, grasp=Grasp("U", 0, 2)),
        _step("Transfer", 1, orientation=0, place="hands"),
        _step("Reach", 0, grasp=Grasp("D", 1, 1)),
        _step("Grasp", 0, grasp=Grasp("D", 1, 1)),
    ]


def _world(facelets=Cube().facelets):
    return CubeWorld(facelets)


def test_a_hand_made_valid_plan_replays_and_turns_the_cube():
    steps = _two_hand_hold() + [_step("Turn", 0, face="D", quarters=-1), _step("Hold", 1, face="D")]
    final = replay(steps, SKILLS, _world())
    assert final.facelets == Cube().apply("D").facelets
    assert final.holds[0] == Grasp("D", 2, 1)  # the gripper turned a quarter with the layer
    assert final.orientation == 0  # the face's own gripper turned: the cube stays put


def test_turning_with_the_two_layer_arm_turns_the_same_face_and_rotates_the_cube():
    steps = _two_hand_hold() + [_step("Turn", 1, face="D", quarters=-1)]
    final = replay(steps, SKILLS, _world())
    assert final.facelets == Cube().apply("D").facelets
    # The body turned a quarter the other way about D's normal (−z): counter-clockwise seen from below.
    import numpy as np
    from manipla.rubik.orientation import ROTATIONS, quarter_rotation

    assert np.array_equal(ROTATIONS[final.orientation], quarter_rotation(np.array([0, 0, -1]), 1))
    assert final.holds == (Grasp("D", 2, 1), Grasp("U", 0, 2))


@pytest.mark.parametrize(
    "broken, reason",
    [
        (lambda s: s[:4] + [_step("Turn", 1, face="U", quarters=1)], "both arms holding"),
        (lambda s: s + [_step("Release", 0), _step("Release", 1)], "drop the cube"),
        (lambda s: s + [_step("Turn", 0, face="U", quarters=1)], "wrong layer count"),
        (lambda s: s[:4] + [_step("Grasp", 0, grasp=Grasp("D", 1, 1))], "has not reached"),
        (lambda s: s[:4] + [_step("Reach", 0, grasp=Grasp("U", 1, 1))], "does not fit"),
        (lambda s: s[:1] + [_step("Reach", 1, grasp=Grasp("F", 0, 2))], "only the top face"),
        (lambda s: s[1:], "not been localised"),
        (lambda s: s + [_step("Transfer", 0, orientation=0, place="hands")], "both arms hold"),
        (lambda s: s + [_step("Teleport", 0)], "unknown skill"),
        (lambda s: s + [_step("Turn", 0, face="D")], "missing parameter"),
    ],
)
def test_broken_plans_fail_loudly_at_the_broken_step(broken, reason):
    steps = broken(_two_hand_hold())
    with pytest.raises(PlanViolation, match=reason) as info:
        replay(steps, SKILLS, _world())
    assert info.value.index < len(steps)


def test_every_produced_plan_replays_and_solves(plans):
    for plan in plans.values():
        final = replay(plan.skills.steps, SKILLS, CubeWorld(plan.facelets, solo_hold_layers=2))
        assert final.cube.is_solved and final.place == "stand" and final.holds == (None, None)


@pytest.mark.parametrize(
    "grasp, sideways", [(Grasp("F", 0, 1), True), (Grasp("B", 2, 1), True), (Grasp("D", 0, 1), False)]
)
def test_a_one_layer_hold_may_carry_the_cube_alone_only_where_the_weight_has_no_moment(grasp, sideways):
    """F0/1 and B180/1 grip a side layer with the jaws horizontal (the weight
    turns the cube in the jaws); D0/1 holds it from below, where the weight
    has no moment about the jaw line."""
    steps = _two_hand_hold()[:4] + [_step("Reach", 0, grasp=grasp), _step("Grasp", 0, grasp=grasp), _step("Release", 1)]
    assert replay(steps, SKILLS, CubeWorld(Cube().facelets, solo_hold_layers=1)).holds == (grasp, None)
    if sideways:
        with pytest.raises(PlanViolation, match="alone sideways by 1 layer") as info:
            replay(steps, SKILLS, CubeWorld(Cube().facelets, solo_hold_layers=2))
        assert info.value.index == len(steps) - 1
    else:
        assert replay(steps, SKILLS, CubeWorld(Cube().facelets, solo_hold_layers=2)).holds == (grasp, None)


def test_turning_the_cube_in_the_hand_into_a_sideways_one_layer_hold_is_caught():
    """D90/1 from below is fine alone; a quarter turn about its jaw axis lays
    it on its side with the jaws still horizontal."""
    from manipla.rubik.orientation import ROTATIONS, quarter_rotation, rotation_index

    turned = rotation_index(quarter_rotation(Grasp("D", 1, 1).jaw_axis(), 1) @ ROTATIONS[0])
    steps = _two_hand_hold() + [_step("Release", 1), _step("Transfer", 0, orientation=turned, place="hands")]
    with pytest.raises(PlanViolation, match="transfer would leave arm 0 holding the cube alone sideways"):
        replay(steps, SKILLS, CubeWorld(Cube().facelets, solo_hold_layers=2))


def test_removing_a_regrasp_from_a_produced_plan_is_caught(plans):
    steps = copy.deepcopy(next(iter(plans.values())).skills.steps)
    first_release = next(i for i, s in enumerate(steps) if s.skill == "Release")
    del steps[first_release : first_release + 3]  # Release, Reach, Grasp of one regrasp gone
    with pytest.raises(PlanViolation):
        replay(steps, SKILLS, CubeWorld(next(iter(plans.values())).facelets))


def test_each_hold_says_how_many_layers_its_arm_holds(plans):
    """Either arm may turn, so the holder grips one layer or two; its note says which (the grasp as
    it was when its partner's turn began: a turn of the other layers turns the cube frame)."""
    for plan in plans.values():
        world = before_turn = CubeWorld(plan.facelets, solo_hold_layers=2)
        for i, step in enumerate(plan.skills.steps):
            if step.skill == "Turn":
                before_turn = world
            if step.skill == "Hold":
                held = before_turn.holds[step.arm]
                assert f"({held.name})" in step.note
                assert ("one layer" in step.note) == (held.depth == 1)
            world = SKILLS[step.skill].apply(world, step.arm, step.params, i)
