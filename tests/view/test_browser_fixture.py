"""A fixture plan's page in a real browser (a module of its own: the Rubik page's browser has closed)."""

import numpy as np
from matplotlib.colors import rgb_to_hsv

from .browser import browser, look_at
from .conftest import FIXTURE_PLAN
from .test_browser import FOV, HEIGHT, WIDTH


def test_a_fixture_plan_in_the_page_shows_both_agents_and_moves_a_base_when_scrubbed(chromium, tmp_path):
    from manipla.fixture.draw import AGENT_COLOURS
    from manipla.view import open_viewer

    viewer = open_viewer(FIXTURE_PLAN, port=0)
    try:
        motion = viewer.scene.motion
        i, j = next(
            (i, j) for i, agent in enumerate(motion.agents) for j, s in enumerate(agent) if j > 0 and s.base.pivots
        )
        start, end = motion.agents[i][j - 1].docked.end_s, motion.agents[i][j].docked.start_s
        with browser(chromium, viewer, tmp_path) as client:
            wxyz, position = look_at(*viewer.scene.views["from above"])
            shots = []
            for t in (start, end):
                viewer.timeline.slider.value = t
                shots.append(
                    client.get_render(
                        HEIGHT, WIDTH, wxyz=wxyz, position=position, fov=FOV, transport_format="png", timeout=60
                    )
                )
        for shot in shots:
            hsv = rgb_to_hsv(shot[..., :3] / 255.0)
            for colour in AGENT_COLOURS[:2]:  # each agent's base plate, in its colour
                target = rgb_to_hsv(np.array([int(colour[k : k + 2], 16) for k in (1, 3, 5)]) / 255.0)
                near = (np.abs(hsv[..., 0] - target[0]) < 0.03) & (hsv[..., 1] > 0.25) & (shot[..., 3] == 255)
                assert near.sum() > 200, colour
        changed = np.abs(shots[1][..., :3].astype(int) - shots[0][..., :3].astype(int)).max(axis=2) > 40
        assert changed.mean() > 0.002, f"only {changed.mean():.3%} of the picture changed"
    finally:
        viewer.close()
