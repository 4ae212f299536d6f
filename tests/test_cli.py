"""The manipla console command."""

import json
import subprocess
import sys

import pytest

from manipla.cli import main
from tests.conftest import SOLVED


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_solve_json(capsys, tables_dir):
    code, out, _ = run(capsys, "cube", "solve", "--moves", "R U R' U'", "--max-length", "4", "--json", "--threads", "1")
    data = json.loads(out)
    assert code == 0
    assert data["length"] <= 4 and data["status"] == "target_met"
    from manipla.cube import Cube

    assert Cube.from_facelets(data["facelets"]).apply(data["moves"]).is_solved


def test_solve_text_random(capsys, tables_dir):
    code, out, _ = run(capsys, "cube", "solve", "--random", "3", "--threads", "1")
    assert code == 0 and "moves (HTM)" in out and "target_met" in out


def test_solve_bad_facelets_names_the_error(capsys):
    code, _, err = run(capsys, "cube", "solve", "UUU")
    assert code == 2 and "54 characters" in err
    code, out, _ = run(capsys, "cube", "solve", SOLVED[:-1] + "U", "--json")
    assert code == 2 and json.loads(out)["error"]["type"] == "ColourCountError"


def test_random_and_show(capsys, tmp_path):
    code, out, _ = run(capsys, "cube", "random", "--seed", "5", "--json")
    facelets = json.loads(out)["facelets"]
    assert code == 0 and len(facelets) == 54
    svg = tmp_path / "net.svg"
    code, out, _ = run(capsys, "cube", "show", facelets, "--svg", str(svg), "--numbers")
    assert code == 0 and len(out.splitlines()) == 9
    assert svg.read_text().startswith("<svg") and "U1" in svg.read_text()


def test_random_scramble(capsys, tables_dir):
    code, out, _ = run(capsys, "cube", "random", "--seed", "9", "--scramble", "--json")
    data = json.loads(out)
    from manipla.cube import Cube

    assert Cube.from_moves(data["scramble"]).facelets == data["facelets"]


def test_tables_listing(capsys, tables_dir):
    code, out, _ = run(capsys, "cube", "tables", "--json")
    data = json.loads(out)
    assert code == 0 and all(
        f["state"] == "valid" for f in data["files"] if f["name"] in ("phase1_prune", "phase2_prune", "cornslice_prune")
    )


def test_source_must_be_unique(capsys):
    code, _, err = run(capsys, "cube", "show", SOLVED, "--moves", "R")
    assert code == 2 and err.startswith("error: FACELETS: give exactly one of")


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["cube"],
        ["cube", "solve"],
        ["cube", "tables"],
        ["demo"],
        ["chain"],
        ["chain", "plan"],
        ["rubik"],
        ["rubik", "plan"],
        ["rubik", "check"],
    ],
)
def test_help_everywhere(argv):
    result = subprocess.run([sys.executable, "-m", "manipla.cli", *argv, "--help"], capture_output=True, text=True)
    assert result.returncode == 0 and "usage: manipla" in result.stdout


def test_demo_json(capsys, tables_dir, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the demo draws its picture into ./demo-out
    # execution is tested on its own (tests/rubik/execute); here the demo plans only
    code, out, _ = run(capsys, "demo", "--seed", "1", "--json", "--no-execute")
    data = json.loads(out)
    rubik = data["rubik"]
    assert code == 0 and rubik["status"] == "success"
    from manipla.cube import Cube

    assert Cube.from_facelets(data["facelets"]).apply(rubik["summary"]["estimates"]["chosen"]["moves"]).is_solved
    assert (tmp_path / rubik["files"]["cell"]).stat().st_size > 10_000
    assert data["run"] == {"status": "skipped", "solved": None}
    chain = data["closed_chain"]
    assert chain["status"] == "success" and chain["dense_residual"] < 1e-9 and chain["dense_clearance"] >= 0
    assert (tmp_path / chain["picture"]).stat().st_size > 10_000


HUGE = "1180591620717411303424"  # 2**70: no machine integer


@pytest.mark.parametrize(
    "flag, argv",
    [
        ("--seed", ["cube", "random", "--seed", "-1"]),
        ("--seed", ["cube", "random", "--seed", HUGE]),
        ("--threads", ["cube", "solve", "--random", "1", "--threads", "0"]),
        ("--threads", ["cube", "solve", "--random", "1", "--threads", HUGE]),
        ("--within", ["cube", "solve", "--random", "1", "--optimal", "--all", "--within", HUGE]),
        ("--max-length", ["cube", "solve", "--random", "1", "--max-length", HUGE]),
        ("--timeout", ["cube", "solve", "--random", "1", "--timeout", "nan"]),
        ("--random", ["cube", "solve", "--random", HUGE]),
        ("--random", ["cube", "show", "--random", "-5"]),
    ],
)
def test_bad_numbers_are_errors_not_tracebacks(capsys, flag, argv):
    code, _, err = run(capsys, *argv)
    assert code == 2 and err.startswith(f"error: {flag}: must be "), err


def test_bad_cube_input_names_its_field_and_stays_short(capsys):
    code, _, err = run(capsys, "cube", "show", "\udcff" * 54)  # undecodable bytes on a command line
    assert code == 2 and err.startswith("error: FACELETS: sticker U1 is '\\udcff'"), err
    code, _, err = run(capsys, "cube", "solve", "--moves", "R U " + "x" * 1_000_000)
    assert code == 2 and err.startswith("error: --moves: move 3 'xxx") and "(1000000 characters)" in err
    assert len(err) < 300


def test_svg_output_is_checked_before_any_work(capsys, tmp_path):
    missing = tmp_path / "no" / "such" / "net.svg"
    # the output is refused first, even with a cube that is bad too
    code, _, err = run(capsys, "cube", "show", "UUU", "--svg", str(missing))
    assert code == 2 and err.startswith(f"error: --svg: {missing}: the folder") and "does not exist" in err
    code, _, err = run(capsys, "cube", "show", "--moves", "R", "--svg", str(tmp_path))
    assert code == 2 and err.strip() == f"error: --svg: {tmp_path}: is a folder"
    assert not missing.parent.exists()
