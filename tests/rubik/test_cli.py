import json

import pytest

from manipla.cli import main


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory, graph, tables_dir):
    path = tmp_path_factory.mktemp("rubik") / "plan.json"
    assert main(["rubik", "plan", "--scramble", "R U F' L2 D B", "-o", str(path), "--json"]) == 0
    return path


def test_plan_writes_a_plan_and_a_json_summary(plan_file, capsys):
    data = json.loads(plan_file.read_text())
    assert data["status"] == "success" and data["format"] == "manipla-rubik-plan"
    assert {s["skill"] for s in data["steps"]} >= {"Localize", "Reach", "Grasp", "Turn", "Release", "Hold"}


def test_show_prints_a_timeline_and_draws_it(plan_file, tmp_path, capsys):
    svg = tmp_path / "t.svg"
    assert main(["rubik", "show", str(plan_file), "--steps", "5", "--svg", str(svg)]) == 0
    out = capsys.readouterr().out
    assert "Localize" in out and "more steps" in out
    assert svg.read_text().startswith("<svg") and "Turn" in svg.read_text()


def test_check_validates_the_plan(plan_file, capsys):
    assert main(["rubik", "check", str(plan_file), "--json", "--resolution", "0.05"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] and report["solved"]


def test_plan_check_re_checks_the_new_plan_with_every_layer(capsys, graph, tables_dir):
    assert main(["rubik", "plan", "--scramble", "U", "--check", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)["check"]
    assert report["ok"] and report["solved"] and report["samples"] > 100
    assert set(report["layers"].values()) == {"passed"} and "dense" in report["layers"]


def test_grasps_picture(tmp_path, capsys):
    out = tmp_path / "g.svg"
    assert main(["rubik", "grasps", "-o", str(out)]) == 0
    assert out.read_text().count("°/") == 8


@pytest.mark.parametrize(
    "argv, message",
    [
        (["rubik", "plan", "--facelets", "UUUUUUUUURRRRRRRRRFFFFFFFFFDDDDDDDDDLLLLLLLLLBBBBBBBBR"], "colour"),
        (["rubik", "plan", "--scramble", "R U X"], "move"),
        (["rubik", "plan", "--random", "1", "--solver-time", "0"], "solver-time"),
        (["rubik", "plan", "--random", "1", "--optimal-time", "-1"], "optimal-time"),
        (["rubik", "plan", "--random", "1", "--cell", "no/such/cell.yaml"], "cell file not found"),
        (["rubik", "show", "no/such/plan.json"], "plan file not found"),
        (["rubik", "check", "no/such/plan.json"], "plan file not found"),
    ],
)
def test_bad_input_gets_a_clear_error(argv, message, capsys):
    assert main(argv + ["--json"]) == 2
    err = json.loads(capsys.readouterr().out)["error"]["message"]
    assert message in err.lower() or message in err


def test_a_file_that_is_not_a_plan_is_refused(tmp_path, capsys):
    other = tmp_path / "x.json"
    other.write_text(json.dumps({"format": "something-else"}))
    assert main(["rubik", "show", str(other)]) == 2
    assert "not a Rubik plan" in capsys.readouterr().err
    other.write_text("{ not json")
    assert main(["rubik", "check", str(other)]) == 2
    assert "not JSON" in capsys.readouterr().err


def test_show_animates_the_whole_plan_sped_up(plan_file, tmp_path, capsys):
    from PIL import Image

    gif = tmp_path / "a.gif"
    duration = json.loads(plan_file.read_text())["duration"]
    speed = duration / 1.2  # about 1.2 s of animation: a few frames to draw
    assert main(["rubik", "show", str(plan_file), "--steps", "0", "--gif", str(gif), "--speed", f"{speed}"]) == 0
    frames = Image.open(gif)
    shown = sum(_frame_ms(frames, k) for k in range(frames.n_frames)) / 1000 * speed
    assert duration <= shown <= duration + 2 * 0.1 * speed  # the plan's every second, and one frame to spare
    assert f"×{speed:g}" in capsys.readouterr().out
    for bad in (["--window", "5", "2"], ["--speed", "0"]):
        assert main(["rubik", "show", str(plan_file), "--gif", str(gif), *bad, "--json"]) == 2


def _frame_ms(image, k: int) -> int:
    image.seek(k)
    return image.info["duration"]


def test_hold_notes_say_how_many_layers_the_holder_grips(plan_file):
    from manipla.cube import Cube
    from manipla.rubik.domain import SKILLS, CubeWorld
    from manipla.rubik.planfile import skills_from_dict
    from manipla.skills import replay

    data = json.loads(plan_file.read_text())
    world = CubeWorld(Cube.from_facelets(data["facelets"]).facelets)
    depths = set()
    for step in skills_from_dict(data).steps:
        if step.skill == "Hold":
            depth = world.holds[step.arm].depth
            assert step.note.startswith("holds one layer" if depth == 1 else "holds the two layers"), step.note
            depths.add(depth)
        world = replay([step], SKILLS, world)
    assert depths  # the plan has Holds to judge


def test_the_package_exports_its_api_lazily():
    import subprocess
    import sys

    import manipla.rubik as rubik

    assert rubik.plan_rubik.__module__ == "manipla.rubik.planner" and "Grasp" in rubik.__all__
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        rubik.nothing
    probe = "import sys, manipla.cli; print('casadi' in sys.modules or 'pinocchio' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True).stdout.strip() == "False"
