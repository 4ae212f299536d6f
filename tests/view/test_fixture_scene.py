"""A fixture plan's scene: bases, PKMs, heads and the tool where the plan puts them, at every time."""

import json
import math

import numpy as np
import pytest

from manipla.fixture.planfile_read import parse_plan
from manipla.view.fixture import FixtureMotion

from .conftest import FIXTURE_PLAN


@pytest.fixture(scope="module")
def motion():
    return FixtureMotion(parse_plan(json.loads(FIXTURE_PLAN.read_text())))


def steps(motion):
    return [(i, j, s) for i, agent in enumerate(motion.agents) for j, s in enumerate(agent)]


def test_a_base_swings_through_its_pivots_onto_the_pins_of_its_next_step(motion):
    moves = 0
    for i, j, s in steps(motion):
        if j == 0 or not s.base.pivots:
            continue
        moves += 1
        start, end = motion.agents[i][j - 1].docked.end_s, s.docked.start_s
        centre, heading, phase = motion.base_at(i, end - 1e-9)
        assert math.dist(centre, (s.base.x, s.base.y)) < 1.0
        assert abs((heading - s.base.heading + math.pi) % (2 * math.pi) - math.pi) < 1e-6
        centre, _, phase = motion.base_at(i, (start + end) / 2)
        assert phase.startswith("base moving")
        pins = [motion.pin_xy[pv.pin] for pv in s.base.pivots]
        # swinging about a pin keeps the base centre one leg-circle radius from it
        circum = motion.prm.base.leg_side / math.sqrt(3)
        assert min(abs(math.dist(centre, p) - circum) for p in pins) < 1.0
        # and the PKM has pulled its head in over the base meanwhile
        config = motion.config_at(i, (start + end) / 2)
        assert config.name == "retract"
        assert config.rho + motion.prm.head.side / math.sqrt(3) <= motion.prm.base.radius + 1e-6
    assert moves >= 3


def test_while_a_head_supports_the_pkm_holds_it_at_the_planned_pose_with_the_planned_legs(motion):
    for i, j, s in steps(motion):
        h = s.head_times
        state = motion.agent_at(i, (h.start_s + h.end_s) / 2)
        assert state.locked and state.phase == f"supports head {s.head + 1}"
        xyz, rotation = motion.head_pose(state)
        x, y, theta = s.pose
        assert math.dist(xyz[:2], (x, y)) < 1.0 and xyz[2] == pytest.approx(motion.prm.pkm.support_height)
        third = 2 * math.pi / 3  # the head is a triangle: the same every 120°
        assert min(abs((rotation - theta) % third), third - abs((rotation - theta) % third)) < 1e-6
        segments = motion.legs(state)
        lengths = np.linalg.norm(segments[:3, 1] - segments[:3, 0], axis=1)
        assert np.allclose(lengths, s.support.legs, atol=1e-6)
        assert np.allclose(segments[4, 1], xyz)


def test_the_tool_runs_through_the_holes_in_the_planned_order(motion):
    holes = list(motion.plan.path.points)
    visits = [
        min(range(len(holes)), key=lambda k: math.dist(motion.tool_at(t), holes[k]))
        for t in np.linspace(0.0, motion.duration, 2000)
        if min(math.dist(motion.tool_at(t), hole) for hole in holes) < 1e-6
    ]
    order = [k for n, k in enumerate(visits) if n == 0 or visits[n - 1] != k]
    assert order == list(range(len(holes)))


def test_the_panel_lists_the_head_and_what_each_agent_does(tmp_path):
    import viser

    from manipla.view.fixture import FixtureScene
    from manipla.view.timeline import Timeline

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        scene = FixtureScene(server, parse_plan(json.loads(FIXTURE_PLAN.read_text())))
        timeline = Timeline(server, "fixture", scene.steps, scene.show, scene.duration)
        first = scene.steps[1]
        timeline.slider.value = (first.start + first.end) / 2
        text = timeline.panel.content
        assert f"### {first.name}" in text and "- PKM φ" in text and "tool at (" in text
        assert text.count("- agent ") == 2 and "supports head" in text
        timeline.close()
    finally:
        server.stop()


def test_the_shipped_plan_is_one_the_fixture_checker_passes(capsys):
    from manipla.cli import main

    assert main(["fixture", "check", str(FIXTURE_PLAN)]) == 0
    assert "0 violations" in capsys.readouterr().out
