"""The Rubik plan's scene: the simulated cell's puzzle cube, arms and fingers posed from the plan."""

import numpy as np
import pytest

from manipla.sim import puzzle_cube as pc


@pytest.fixture(scope="module")
def scene(rubik_viewer):
    return rubik_viewer.scene


def turns(scene):
    return [(step, before, after) for step, _, before, after in scene.timeline if step.skill == "Turn"]


def test_the_physical_cube_reads_as_the_plan_says_after_every_turn_and_solved_at_the_end(scene):
    from manipla.cube import Cube

    scene.pose(0.0)
    start = pc.read_state(scene.model, scene.data, scene.world.cube)
    assert start.facelets == Cube.from_facelets(scene.plan["facelets"]).facelets and start.aligned
    for step, before, after in turns(scene):
        scene.pose(step.start + 0.999 * step.duration)
        assert pc.read_state(scene.model, scene.data, scene.world.cube, tolerance_deg=1.0).facelets == after.facelets
        scene.pose(step.end + 1e-6)
        reading = pc.read_state(scene.model, scene.data, scene.world.cube)
        assert reading.facelets == after.facelets and reading.aligned
    scene.pose(scene.duration)
    assert pc.read_state(scene.model, scene.data, scene.world.cube).facelets == "".join(f * 9 for f in "URFDLB")


def test_a_turning_layer_rides_with_the_gripper_that_turns_it_and_the_rest_with_the_other(scene):
    cube = scene.world.cube
    for step, _, _ in turns(scene):
        m0 = scene.pose(step.start + 1e-9)
        start = scene.data.xmat[[c.body for c in cube.cubies]].reshape(-1, 3, 3).copy()
        axis = np.asarray(pc.AXES[step.params.face], float)
        layer = [
            k
            for k, R in enumerate(cube.relative_rotations(scene.data))
            if (R @ np.asarray(cube.cubies[k].home)) @ axis > 0.5
        ]
        assert len(layer) == 9
        m = scene.pose(step.start + 0.4 * step.duration)
        now = scene.data.xmat[[c.body for c in cube.cubies]].reshape(-1, 3, 3)
        # the layer's gripper and the other one each carry their part from where it was at the start
        assert np.allclose(m0.T_layer, m0.T_body)
        by_layer, by_body = (T[:3, :3] @ m0.T_body[:3, :3].T for T in (m.T_layer, m.T_body))
        for k in range(len(cube.cubies)):
            expected = (by_layer if k in layer else by_body) @ start[k]
            assert np.allclose(now[k], expected, atol=1e-9), (step.params, cube.cubies[k].name)
        relative = m.T_body[:3, :3].T @ m.T_layer[:3, :3]
        angle = np.degrees(np.arccos(np.clip((np.trace(relative) - 1) / 2, -1, 1)))
        assert angle == pytest.approx(0.4 * abs(step.params.quarters) * 90, abs=1.0)


def test_the_fingers_are_open_until_a_grasp_and_closed_on_the_cube_while_they_hold_it(scene):
    opening = scene.cell.gripper.finger_opening
    scene.pose(0.0)
    assert np.allclose([scene.data.qpos[i] for arm in scene.finger_qpos for i in arm], 0.0)
    step, before, _ = turns(scene)[0]
    scene.pose(step.start + step.duration / 2)
    assert all(h is not None for h in before.holds)
    assert np.allclose([scene.data.qpos[i] for arm in scene.finger_qpos for i in arm], opening)
    grasp = next(s for s, *_ in scene.timeline if s.skill == "Grasp")
    scene.pose(grasp.start + grasp.duration / 2)
    fingers = scene.finger_qpos[grasp.arm]
    assert np.allclose(scene.data.qpos[fingers], opening / 2)


def test_the_panel_names_the_step_and_gives_its_numbers(rubik_viewer):
    step, _, _ = turns(rubik_viewer.scene)[0]
    rubik_viewer.timeline.slider.value = step.start + step.duration / 2
    text = rubik_viewer.timeline.panel.content
    assert f"### Turn {step.params.move}" in text
    assert f"turn: face {step.params.face} by {step.params.quarters * 90:+d}°" in text
    assert "control: position-force, task frame cube" in text and "- rz: velocity" in text
    assert f"{step.start:.2f} – {step.end:.2f} s" in text
    assert "joints" in text and text.count("°") >= 3


def test_the_cube_stands_where_the_plans_localize_step_expects_it(tmp_path):
    import json

    import viser

    from manipla.view.rubik import RubikScene

    from .conftest import PLAN

    plan = json.loads(PLAN.read_text())
    stand = [0.01, -0.31, 0.5285]
    plan["steps"][0]["params"]["cube_position_m"] = stand
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        scene = RubikScene(server, plan)
        scene.pose(0.0)
        assert np.allclose(scene.data.xpos[scene.world.cube.core], stand)
    finally:
        server.stop()
