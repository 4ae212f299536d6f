"""`manipla rubik see`: bad input exits 2 naming the argument; --json prints one JSON object."""

import json

import pytest

from manipla.cli import main


@pytest.mark.parametrize(
    "argv, field",
    [
        (["--noise", "-1"], "noise"),
        (["--lighting", "neon"], "lighting"),
        (["--scramble", "R Q"], "scramble"),
        (["--random", "-3"], "random"),
    ],
)
def test_bad_input_exits_2_naming_the_field(capsys, argv, field):
    assert main(["rubik", "see", *argv]) == 2
    assert capsys.readouterr().err.startswith(f"error: {field}: ")


def test_json_reads_a_scrambled_cube_and_compares_it_with_the_ground_truth(capsys, rendering, tmp_path):
    code = main(["rubik", "see", "--scramble", "R U F'", "--json", "--save", str(tmp_path)])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report["status"] == "ok" and report["matches_ground_truth"]
    assert report["facelets"] == report["ground_truth"] and len(report["confidence"]) == 54
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"view_{f}.png" for f in sorted("URFDLB")]
