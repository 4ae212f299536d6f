"""`manipla chain plan`: text, JSON, picture, trajectory, bad input."""

import json
import re

from manipla.cli import main


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_plan_json_with_plot_and_trajectory(capsys, tmp_path, scene_file):
    png, traj = tmp_path / "plan.png", tmp_path / "traj.json"
    code, out, _ = run(
        capsys, "chain", "plan", scene_file("beam_over_box"), "--json", "--plot", png, "--trajectory", traj
    )
    data = json.loads(out)
    assert code == 0 and data["status"] == "success"
    assert data["metrics"]["dense_residual"] < 1e-9 and data["metrics"]["dense_clearance"] >= 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    trajectory = json.loads(traj.read_text())
    assert trajectory["duration"] > 0 and len(trajectory["q"][0]) == 10
    assert trajectory["t"][-1] == trajectory["duration"]
    # the file carries its scene, and where the scene file is from it (robot files are named relative to it)
    assert trajectory["format"] == "manipla.chain.trajectory/1" and trajectory["scene"]["name"] == "beam_over_box"
    assert (traj.parent / trajectory["scene_file"]).resolve() == scene_file("beam_over_box").resolve()


def test_plan_text(capsys, scene_file):
    code, out, _ = run(capsys, "chain", "plan", scene_file("beam"), "--intervals", "12")
    assert code == 0 and "beam: success" in out and "independent check" in out
    # stats.cpu_time already includes the set-up: it is printed as a part, not added.
    match = re.search(r"([0-9.]+) s CPU, of which ([0-9.]+) s set-up", out)
    assert match and float(match[2]) <= float(match[1]), out
    assert "initial path: straight" in out


def test_bad_scene_and_bad_options(capsys, tmp_path, scene_file):
    code, _, err = run(capsys, "chain", "plan", tmp_path / "missing.yaml")
    assert code == 2 and "not found" in err
    code, out, _ = run(capsys, "chain", "plan", scene_file("beam"), "--intervals", "1", "--json")
    assert code == 2 and "--intervals" in json.loads(out)["error"]["message"]
    code, _, err = run(capsys, "chain", "plan", scene_file("beam"), "--margin", "nan")
    assert code == 2 and "--margin" in err
    for flag, where in (("--plot", tmp_path / "no" / "such" / "p.png"), ("--trajectory", tmp_path)):
        code, _, err = run(capsys, "chain", "plan", scene_file("beam"), flag, where)  # refused before planning
        assert code == 2 and err.startswith(f"error: {flag}: ") and "Traceback" not in err
