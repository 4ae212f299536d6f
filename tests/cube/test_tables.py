"""The table cache: damaged files are detected and rebuilt, never used."""

import functools
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import zlib

import pytest

from manipla.cube import Cube, solve
from manipla.cube import tables
from manipla.cube.errors import TableCacheError


@functools.cache
def _valid_files(tables_dir) -> dict:
    """The shared cache's valid files (checked once: reading them all takes seconds)."""
    return {f.name: f.path for f in tables.table_files(tables_dir) if f.state == "valid"}


def _copy(tables_dir, folder, names=tables.PRESET_FILES["small"]):
    """The shared cache's valid files of these tables, copied into ``folder``."""
    for name, path in _valid_files(tables_dir).items():
        if name in names:
            shutil.copy(path, folder / path.name)


@pytest.fixture
def copied_cache(tables_dir, tmp_path):
    _copy(tables_dir, tmp_path)
    yield tmp_path
    tables.load(tables_dir, progress=False)  # back to the shared tables


def _file(folder, name):
    return next(f for f in tables.table_files(folder) if f.name == name)


def _temporaries(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def _default_sigint():
    # A child inherits ignored signals and the signal mask; start it as a
    # terminal would, whatever its parent (a background job, say) set.
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def _cornslice(folder):
    return next(f for f in tables.table_files(folder) if f.name == "cornslice_prune")


def test_listing(tables_dir):
    tables.load(tables_dir, progress=False, optimal=True)
    files = tables.table_files(tables_dir)
    assert {f.name for f in files} >= {"phase1_prune", "phase2_prune", "cornslice_prune", "corners_pdb"}
    assert all(f.state == "valid" and f.size_bytes > 0 for f in files if f.name in tables.PRESET_FILES["small"])


@pytest.mark.parametrize("damage", ["flip", "truncate", "version", "delete"])
def test_damaged_file_is_detected_and_rebuilt(copied_cache, damage):
    path = _cornslice(copied_cache).path
    data = bytearray(path.read_bytes())
    good_size = len(data)
    if damage == "flip":
        data[-100] ^= 0x01
        path.write_bytes(data)
    elif damage == "truncate":
        path.write_bytes(data[: len(data) // 2])
    elif damage == "version":
        data[8] ^= 0xFF
        path.write_bytes(data)
    else:
        path.unlink()
    assert _cornslice(copied_cache).state != "valid"
    tables.load(copied_cache, progress=False)
    after = _cornslice(copied_cache)
    assert after.state == "valid" and after.size_bytes == good_size
    c = Cube.random(8)
    sol = solve(c, max_length=20, threads=1, cache=copied_cache)
    assert c.apply(sol.moves).is_solved


def test_unwritable_folder_gives_a_clear_error(tmp_path):
    from manipla.cube.errors import TableCacheError

    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(TableCacheError, match="table cache"):
        tables.load(blocker / "sub", progress=False)
    with pytest.raises(TableCacheError, match=f"^table cache: {blocker} is a file, not a folder"):
        tables.load(blocker, progress=False)
    assert blocker.read_text() == "not a folder"


def test_an_unwritable_folder_is_reported_before_any_table_is_built(tmp_path, monkeypatch):
    from manipla import _cube

    calls = []
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(TableCacheError, match="cannot create"):
        _cube.load_tables(str(blocker / "sub"), lambda *report: calls.append(report))
    assert calls == []  # no build started


def test_an_error_in_the_progress_callback_stops_the_build_at_once(copied_cache, monkeypatch):
    # A Ctrl-C while a progress bar draws raises KeyboardInterrupt in the bar's callback.
    (copied_cache / _file(copied_cache, "corners_pdb").path.name).unlink(missing_ok=True)
    calls = []

    def interrupted_bar(self, name, done, total):
        calls.append((name, done))
        if len(calls) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(tables._ProgressBar, "__call__", interrupted_bar)
    with pytest.raises(KeyboardInterrupt):
        tables.load(copied_cache, progress=True, optimal=True)
    assert len(calls) == 2 and calls[0][0] == "corners_pdb"  # not one report more
    assert _file(copied_cache, "corners_pdb").state == "missing" and _temporaries(copied_cache) == []


def test_ctrl_c_stops_tables_build_while_its_bars_show(tables_dir, tmp_path):
    _copy(tables_dir, tmp_path, ("phase1_prune", "cornslice_prune"))  # phase 2 is left to build (seconds)
    code = (
        "import sys\nfrom manipla.cli import main\n"
        f"sys.exit(main(['cube', 'tables', 'build', '--cache', {str(tmp_path)!r}]))"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=_default_sigint
    )
    seen = b""
    while b"building phase2_prune" not in seen:  # the bar is drawn: the build is under way
        chunk = proc.stderr.read1(4096)
        assert chunk, f"the build ended before its bar showed: {seen.decode(errors='replace')}"
        seen += chunk
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("Ctrl-C did not stop the build")
    stopped_in = time.monotonic() - t0
    assert proc.returncode == 130 and b"ready in" not in out, (out, err[-500:])
    assert (seen + err).endswith(b"\ninterrupted\n"), err[-300:]  # on a line of its own, the bar ended
    assert b"Traceback" not in err
    assert stopped_in < 30  # the build itself takes longer on a loaded machine; normally 0.1 s
    assert _file(tmp_path, "phase2_prune").state == "missing" and _temporaries(tmp_path) == []
    # what the folder holds is complete tables only: the two copied, nothing partial
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cornslice_prune.v2.bin", "phase1_prune.v2.bin"]
    assert {f.name: f.state for f in tables.table_files(tmp_path) if f.size_bytes is not None} == {
        "phase1_prune": "valid",
        "cornslice_prune": "valid",
    }


@pytest.mark.parametrize("delay_s", [0.3, 0.8, 1.5])
def test_ctrl_c_while_the_command_starts_is_no_traceback(tmp_path, delay_s):
    # The parser imports every package's commands, which takes seconds: a Ctrl-C then printed a
    # KeyboardInterrupt traceback. Before Python installs its handler the default action ends it quietly.
    code = f"import sys\nfrom manipla.cli import main\nsys.exit(main(['cube', 'tables', '--cache', {str(tmp_path)!r}]))"
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=_default_sigint
    )
    time.sleep(delay_s)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert b"Traceback" not in err, err[-800:].decode(errors="replace")
    assert proc.returncode in (130, -signal.SIGINT, 0), proc.returncode  # 0: it was done before the signal
    if proc.returncode == 130:
        assert err.endswith(b"interrupted\n")
    assert list(tmp_path.iterdir()) == []  # listing writes nothing


def test_a_fifo_at_a_table_path_is_refused_not_waited_on(copied_cache):
    path = _file(copied_cache, "cornslice_prune").path
    path.unlink()
    os.mkfifo(path)
    # in a child process: the old behaviour was to wait for a writer forever
    code = (
        "import sys\nfrom manipla.cli import main\n"
        f"sys.exit(main(['cube', 'tables', 'build', '--cache', {str(copied_cache)!r}]))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr[-500:]
    assert done.stderr.startswith(f"error: table cache: {path} is a FIFO, not a regular file: remove it")
    assert path.is_fifo()  # refused, not replaced
    assert _file(copied_cache, "cornslice_prune").state == f"invalid: {path} is a FIFO, not a regular file"


def test_a_file_larger_than_its_table_is_refused_unread(copied_cache):
    # a sparse file: nothing on disk, but reading it whole would take its size in memory
    path = _file(copied_cache, "cornslice_prune").path
    good = path.read_bytes()
    os.truncate(path, 300 * 2**20)
    t0 = time.perf_counter()
    state = _file(copied_cache, "cornslice_prune").state
    assert state == f"invalid: {300 * 2**20} bytes, more than the table can be ({64 + 967680 + 8})", state
    assert time.perf_counter() - t0 < 1.0
    tables.load(copied_cache, progress=False)  # rebuilt in its place
    assert path.read_bytes() == good


def _with_checksum(data: bytearray) -> bytearray:
    data[60:64] = zlib.crc32(bytes(data[64:])).to_bytes(4, "little")
    return data


@pytest.mark.parametrize(
    "name, offset",
    [("cornslice_prune", 5000), ("phase1_prune", 10**6), ("phase2_prune", 10**6), ("corners_pdb", 10**5)],
)
def test_a_table_altered_under_a_recomputed_checksum_is_not_trusted(copied_cache, name, offset):
    path = _file(copied_cache, name).path
    good = path.read_bytes()
    data = bytearray(good)
    data[64 + offset] ^= 0x01  # one entry's distance changed (by 1, or 1 <-> 0 mod 3)
    path.write_bytes(_with_checksum(data))
    assert _file(copied_cache, name).state.startswith("invalid: depth histogram differs from the committed one")
    if name == "cornslice_prune":  # the small one: rebuilt, and the same as before
        tables.load(copied_cache, progress=False)
        assert _file(copied_cache, name).state == "valid" and path.read_bytes() == good


def test_two_entries_swapped_under_a_recomputed_checksum_are_seen(copied_cache):
    # A swap keeps the depth histogram; the payload's committed CRC-32 still differs.
    path = _file(copied_cache, "cornslice_prune").path
    good = path.read_bytes()
    data = bytearray(good)
    i = 64 + 5000
    j = next(k for k in range(i + 1, len(data)) if data[k] != data[i])  # one byte per entry: its distance
    data[i], data[j] = data[j], data[i]
    path.write_bytes(_with_checksum(data))
    state = _file(copied_cache, "cornslice_prune").state
    assert state.startswith("invalid: contents differ from the committed table's (CRC-32 "), state
    tables.load(copied_cache, progress=False)
    assert _file(copied_cache, "cornslice_prune").state == "valid" and path.read_bytes() == good


def test_temporaries_of_writers_that_died_are_removed(tables_dir, tmp_path):
    _copy(tables_dir, tmp_path, ("phase1_prune", "cornslice_prune"))
    code = f"from manipla.cube import tables\ntables.load({str(tmp_path)!r}, progress=False)"
    writer = subprocess.Popen([sys.executable, "-c", code])
    deadline = time.monotonic() + 60
    while not _temporaries(tmp_path):  # made before the build starts
        assert writer.poll() is None and time.monotonic() < deadline, "no temporary file while building"
        time.sleep(0.05)
    writer.kill()  # mid-build: the temporary file stays behind
    writer.wait()
    left = _temporaries(tmp_path)
    assert left and left[0].startswith(f".phase2_prune.{writer.pid}-")
    # one of a live writer is kept
    sleeper = subprocess.Popen(["sleep", "60"])
    live = tmp_path / f".phase2_prune.{sleeper.pid}-0.tmp"
    live.write_bytes(b"partial")
    # under this process's id, from an earlier run that had it (a container's process has the same id
    # each run), and a day old under a live process's id (the id taken since): both removed
    (tmp_path / f".phase2_prune.{os.getpid()}-0.tmp").write_bytes(b"partial")
    aged = tmp_path / f".phase2_prune.{sleeper.pid}-1.tmp"
    aged.write_bytes(b"partial")
    day_ago = time.time() - 25 * 3600
    os.utime(aged, (day_ago, day_ago))
    try:
        _copy(tables_dir, tmp_path, ("phase2_prune",))  # so that loading builds nothing
        tables.load(tmp_path, progress=False)
        assert _temporaries(tmp_path) == [live.name]
    finally:
        sleeper.kill()
        sleeper.wait()
        tables.load(tables_dir, progress=False)


_LOAD_INTERRUPTED = """
import json, os, signal, sys, threading, time
from manipla.cube import tables

def load(folder):
    tables.load(folder, progress=False, optimal=True, preset="large")

step, folders = float(sys.argv[2]), sys.argv[3:]
load(folders.pop())  # the first load warms the page cache (and this process's memory)
# A Ctrl-C 1, 2, 3, ... steps into a load (of another folder each time: loaded afresh, not served
# from memory), until a load ends first: every part of the load is hit, however long it takes.
for k, folder in enumerate(folders, start=1):
    sent = []
    def ctrl_c():
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)
    timer = threading.Timer(k * step, ctrl_c)
    done = False
    try:
        timer.start()
        load(folder)
        done = True
        timer.cancel()
        timer.join()
        if sent:
            time.sleep(2)  # sent as the load ended: it comes during this
        outcome = "loaded first"
    except KeyboardInterrupt:
        outcome = "loaded first" if done else time.monotonic() - sent[0]
    print(json.dumps([k * step, outcome]), flush=True)
    if outcome == "loaded first":
        break
load(sys.argv[1])  # an interrupted load leaves nothing in the way of the next
print(json.dumps(["loaded", tables.table_files(sys.argv[1])[0].state]), flush=True)
"""


@pytest.mark.wall_clock
def test_ctrl_c_while_the_large_preset_loads_acts_at_once(tables_dir, tmp_path):
    # Before, the large table's symmetry classes (seconds) and its 795 MiB read ran with no stop
    # check: a Ctrl-C took 1-4 s to act. Each folder links to the shared files (read, never written).
    valid = _valid_files(tables_dir)
    if "optimal_large_prune" not in valid:
        pytest.skip("no valid large table in the shared cache: `make test` builds it first, in `cargo test`")
    step, most = 0.15, 12  # a load takes 0.7 s on two quiet cores, 2 s when they are shared
    folders = []
    for k in range(most + 2):
        folder = tmp_path / f"cache{k}"
        folder.mkdir()
        for name in tables.PRESET_FILES["large"]:
            (folder / valid[name].name).symlink_to(valid[name])
        folders.append(folder)
    done = subprocess.run(
        [sys.executable, "-c", _LOAD_INTERRUPTED, str(folders[0]), str(step), *map(str, folders[1:])],
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=_default_sigint,
    )
    assert done.returncode == 0, done.stderr[-800:]
    lines = [json.loads(line) for line in done.stdout.splitlines()]
    assert lines[-1] == ["loaded", "valid"], done.stdout
    latencies = [outcome for _, outcome in lines[:-1] if outcome != "loaded first"]
    # The two-phase tables, the symmetry classes and the large table's read each take 0.15 s or more.
    assert len(latencies) >= 3, done.stdout
    # normally 0.05 s or less; 0.5 on a loaded machine
    assert max(latencies) < 0.5, done.stdout
    for folder in folders:  # nothing written: the links, and no temporaries
        assert sorted(p.name for p in folder.iterdir()) == sorted(valid[n].name for n in tables.PRESET_FILES["large"])
        assert all(p.is_symlink() for p in folder.iterdir())
