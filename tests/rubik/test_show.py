"""The timeline picture and the step labels, read back from what they draw (no planning: the
shipped example plan and synthetic step lists)."""

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

from hypothesis import given, settings, strategies as st

from manipla.cube import Cube
from manipla.rubik.domain import SKILLS, CubeWorld
from manipla.rubik.labels import step_labels
from manipla.rubik.planfile import skills_from_dict
from manipla.rubik.show import timeline_svg, timeline_text
from manipla.skills import replay

SHIPPED = Path(__file__).parents[2] / "examples" / "rubik" / "plan_short.json"
NS = "{http://www.w3.org/2000/svg}"
CHAR_PX = 6.5  # this test's own estimate of one character's width at font size 10 (sans-serif)
OPPOSITE = {"U": "D", "D": "U", "R": "L", "L": "R", "F": "B", "B": "F"}


def _shipped() -> dict:
    return json.loads(SHIPPED.read_text())


def _text_width(element) -> float:
    size = float(element.get("font-size") or 10)
    return len(element.text or "") * CHAR_PX * size / 10


def _drawn(data: dict) -> tuple[ET.Element, dict]:
    root = ET.fromstring(timeline_svg(data, ["left", "right"]))
    return root, {int(g.get("data-step")): g for g in root.iter(f"{NS}g")}


def _assert_every_step_drawn_whole(data: dict) -> None:
    root, groups = _drawn(data)
    width = float(root.get("width"))
    assert set(groups) == set(range(len(data["steps"])))
    drawn = []
    for i, step in enumerate(data["steps"]):
        rects = groups[i].findall(f"{NS}rect")
        end = step["start"] + step["duration"]
        rows = math.floor(step["start"] / 60), math.floor(max(step["start"], end - 1e-6) / 60)
        assert len(rects) == rows[1] - rows[0] + 1, f"step {i} crosses rows {rows}: {len(rects)} bars"
        for r in rects:
            x, w = float(r.get("x")), float(r.get("width"))
            assert 0 <= x and x + w <= width + 1e-6, f"step {i}'s bar {x}+{w} leaves the {width} px picture"
        drawn.append((step["duration"], sum(float(r.get("width")) for r in rects), len(rects)))
    longest = max(drawn)
    if longest[0] > 1:  # split bars add up to the whole step at one scale (each bar at least 1 px wide)
        px_per_s = longest[1] / longest[0]
        for duration, width, bars in drawn:
            assert abs(width - duration * px_per_s) <= bars * 1.0 + 0.1, (duration, width, bars)


def _assert_labels_fit(data: dict) -> None:
    root, groups = _drawn(data)
    width = float(root.get("width"))
    for g in groups.values():
        rects = g.findall(f"{NS}rect")
        for text in g.findall(f"{NS}text"):
            x, y = float(text.get("x")), float(text.get("y"))
            box = next(
                r
                for r in rects
                if float(r.get("x")) <= x <= float(r.get("x")) + float(r.get("width"))
                and float(r.get("y")) <= y <= float(r.get("y")) + float(r.get("height"))
            )
            room = float(box.get("x")) + float(box.get("width")) - x
            assert _text_width(text) + 1 <= room, f"label {text.text!r} ({_text_width(text):.0f} px) in {room:.0f} px"
    for text in root.iter(f"{NS}text"):
        assert float(text.get("x")) + _text_width(text) <= width, f"{text.text!r} runs off the picture"


def test_the_shipped_plan_is_drawn_whole_with_localize_and_the_step_across_a_row_split():
    data = _shipped()
    _assert_every_step_drawn_whole(data)
    _assert_labels_fit(data)
    _, groups = _drawn(data)
    localize = [g for g in groups.values() if g.get("data-skill") == "Localize"]
    assert localize and all(g.findall(f"{NS}rect") for g in localize)
    assert any(len(g.findall(f"{NS}rect")) == 2 for g in groups.values())  # the Release at 59.7–60.0 s


_STEP = st.tuples(
    st.sampled_from(["Reach", "Release", "Localize"]),
    st.sampled_from([0, 1]),
    st.floats(0, 200) | st.sampled_from([0.0, 59.9999999, 60.0, 119.5]),
    st.floats(0, 30) | st.sampled_from([0.0, 0.5, 1e-7, 60.0]),
)


@settings(max_examples=40, deadline=None)
@given(st.lists(_STEP, min_size=1, max_size=30))
def test_any_steps_are_drawn_inside_the_picture_split_across_rows(raw):
    steps = [
        {
            "skill": skill,
            "arm": None if skill == "Localize" else arm,
            "params": {"grasp": None} if skill == "Reach" else {},
            "start": start,
            "duration": duration,
            "note": "home",
        }
        for skill, arm, start, duration in raw
    ]
    data = {"cell": "test", "estimates": {}, "steps": steps}
    _assert_every_step_drawn_whole(data)
    _assert_labels_fit(data)


def test_turn_labels_name_the_gripped_face_as_the_symbolic_replay_has_it():
    data = _shipped()
    steps = skills_from_dict(data).steps
    world = CubeWorld(Cube.from_facelets(data["facelets"]).facelets)
    turns = 0
    for step, label in zip(steps, step_labels(data["steps"])):
        if step.skill == "Turn":
            grip = world.holds[step.arm]
            made, move = label.full.split()[0], step.params.move
            assert made[0] == grip.face and ("w" in made) == (grip.depth == 2)
            assert grip.face == (move[0] if grip.depth == 1 else OPPOSITE[move[0]])
            turns += 1
        world = replay([step], SKILLS, world)
    assert turns == 4


def test_only_the_first_transfer_to_the_hands_is_a_pick_up_the_rest_are_reorientations():
    data = _shipped()
    labels = [label.full for s, label in zip(data["steps"], step_labels(data["steps"])) if s["skill"] == "Transfer"]
    assert labels[0] == "to the hands" and labels[-1] == "to the stand"
    assert labels[1:-1] and all(label.startswith("reorient") for label in labels[1:-1])
    assert timeline_text(data, ["left", "right"]).count("to the hands") == 1
