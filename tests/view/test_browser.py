"""The viewer's page in a real browser: what it draws, and that the timeline moves it."""

import numpy as np
import pytest
from matplotlib.colors import rgb_to_hsv

from manipla.view.rubik import VIEWS

from .browser import browser, look_at, project

HEIGHT, WIDTH, FOV = 360, 480, np.radians(60)
# Hue bands (degrees) of the stickers as the page draws them lit; white is unsaturated and bright.
HUES = {"R": [(340, 360), (0, 8)], "L": [(10, 35)], "D": [(45, 65)], "F": [(100, 160)], "B": [(200, 250)]}


@pytest.fixture(scope="module")
def page(chromium, rubik_viewer, tmp_path_factory):
    with browser(chromium, rubik_viewer, tmp_path_factory.mktemp("browser")) as client:
        yield client


def render(client, view: str):
    wxyz, position = look_at(*VIEWS[view])
    image = client.get_render(HEIGHT, WIDTH, wxyz=wxyz, position=position, fov=FOV, transport_format="png", timeout=60)
    return image, (wxyz, position)


def sticker_pixels(image, box) -> dict[str, int]:
    """Pixels of each sticker colour inside the box (columns, rows) where the cube is."""
    (c0, r0), (c1, r1) = np.floor(box.min(axis=0)).astype(int), np.ceil(box.max(axis=0)).astype(int)
    crop = image[max(r0, 0) : r1, max(c0, 0) : c1]
    opaque = crop[..., 3] == 255
    hsv = rgb_to_hsv(crop[..., :3] / 255.0)
    hue, sat, val = hsv[..., 0] * 360, hsv[..., 1], hsv[..., 2]
    vivid = opaque & (sat > 0.5) & (val > 0.3)
    counts = {
        face: int(sum((vivid & (hue >= lo) & (hue < hi)).sum() for lo, hi in bands)) for face, bands in HUES.items()
    }
    counts["U"] = int((opaque & (sat < 0.06) & (val > 0.75)).sum())
    return counts


def test_the_page_draws_the_cell_and_the_cube_shows_its_six_sticker_colours(page, rubik_viewer):
    rubik_viewer.timeline.slider.value = 0.0
    image, (wxyz, position) = render(page, "cube on its stand")
    assert image.shape == (HEIGHT, WIDTH, 4)
    opaque = image[..., 3] == 255
    assert 0.3 < opaque.mean() < 1.0, "the table, the arm and the cube fill part of the picture, not all of it"
    assert image[opaque][:, :3].std() > 20, "not one flat colour"
    cell = rubik_viewer.scene.cell
    corners = cell.stand + cell.cube_size / 2 * np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    counts = sticker_pixels(image, project(corners, wxyz, position, FOV, HEIGHT, WIDTH))
    # R U F D scrambled, U up on its stand: its U, R and F faces, which this view sees, show all six colours
    assert all(n >= 40 for n in counts.values()), counts


def test_scrubbing_the_timeline_turns_the_layer_in_the_page(page, rubik_viewer):
    steps = rubik_viewer.scene.timeline
    turn = next(s for s, *_ in steps if s.skill == "Turn")
    timeline = rubik_viewer.timeline
    timeline.slider.value = turn.start
    before, _ = render(page, "cube in the hands")
    nodes = rubik_viewer.scene.view.nodes
    poses = {body: np.array(node.wxyz) for body, node in nodes.items()}
    timeline.slider.value = turn.start + turn.duration / 2
    during, _ = render(page, "cube in the hands")
    moved = [body for body, node in nodes.items() if not np.allclose(node.wxyz, poses[body], atol=1e-6)]
    assert len(moved) >= 9, "the turning layer's nine cubies (and the gripper turning it) have new poses"
    changed = np.abs(during[..., :3].astype(int) - before[..., :3].astype(int)).max(axis=2) > 40
    assert changed.mean() > 0.01, f"only {changed.mean():.2%} of the picture changed"
    assert f"### {turn.skill} {turn.params.move}" in timeline.panel.content


def test_play_advances_the_timeline_and_pause_stops_it(rubik_viewer):
    import time

    timeline = rubik_viewer.timeline
    timeline.slider.value = 1.0
    timeline.speed.value = "4"
    timeline.toggle()
    time.sleep(0.5)
    timeline.toggle()
    stopped = timeline.slider.value
    time.sleep(0.2)
    assert 1.5 < stopped < 5.0 and timeline.slider.value == stopped
    assert timeline.play.label == "Play"
    timeline.speed.value = "1"
