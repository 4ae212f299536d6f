"""The two-phase `fast` preset: its phase-1 move table changes how fast the
search runs, never what it finds."""

import json
import subprocess
import sys

import pytest

from manipla.cli import main
from manipla.cube import tables

# In a fresh process: the small tables first, then the fast ones (once
# loaded, the fast tables also serve `small` requests in that process).
SAME_SOLUTIONS = """
import json
from manipla.cube import Cube, solve, tables
states = [Cube.random(1000 + i) for i in range(40)]
rows = {}
for preset in ("small", "fast"):
    tables.load(progress=False, preset=preset)
    rows[preset] = [
        (" ".join(map(str, s.moves)), s.nodes, c.apply(s.moves).is_solved)
        for c in states
        for s in [solve(c, max_length=target, timeout=None, threads=1, progress=False, preset=preset)
                  for target in (20, None)]
    ]
print(json.dumps(rows))
"""


def test_the_fast_preset_finds_the_same_solutions_with_fewer_nodes(tables_dir):
    out = subprocess.run([sys.executable, "-c", SAME_SOLUTIONS], capture_output=True, text=True, check=True)
    rows = json.loads(out.stdout)
    small, fast = rows["small"], rows["fast"]
    assert all(solved for _, _, solved in small + fast)
    assert [moves for moves, _, _ in small] == [moves for moves, _, _ in fast]
    small_nodes, fast_nodes = sum(n for _, n, _ in small), sum(n for _, n, _ in fast)
    assert 3 * fast_nodes < small_nodes, (fast_nodes, small_nodes)


def test_the_fast_preset_has_its_table_file_and_command_line_choice(tables_dir, capsys):
    tables.load(progress=False, preset="fast")
    files = {f.name: f for f in tables.table_files()}
    assert files["phase1_moves"].state == "valid"
    assert files["phase1_moves"].size_bytes == 64 + 4 * 64430 * 2187
    code = main(["cube", "solve", "--random", "5", "--preset", "fast", "--json", "--threads", "1"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "target_met" and len(data["moves"].split()) <= 20


@pytest.mark.parametrize("preset", ["huge", "", "Fast"])
def test_an_unknown_preset_is_named(preset):
    from manipla.cube import Cube, solve

    with pytest.raises(ValueError, match="preset"):
        solve(Cube(), preset=preset)
    with pytest.raises(ValueError, match="preset"):
        tables.load(progress=False, preset=preset)
