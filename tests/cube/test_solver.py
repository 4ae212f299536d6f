"""Two-phase solver through the Python API."""

import threading
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from manipla.cube import CancelToken, Cube, moves, random_scramble, solve

SUPERFLIP = "U R2 F B R B2 R U2 L B2 R U' D' R2 F R' L B2 U2 F2"


@settings(max_examples=60)
@given(st.integers(min_value=0, max_value=2**64 - 1))
def test_random_states_are_solved(tables_dir, seed):
    c = Cube.random(seed)
    sol = solve(c, max_length=20, threads=1)
    assert sol.target_met
    assert sol.length <= 20
    assert c.apply(sol.moves).is_solved


def test_superflip_in_twenty(tables_dir):
    c = Cube.from_moves(SUPERFLIP)
    assert all(x == 1 for x in c.cubies["eo"]) and c.cubies["ep"] == list(range(12))
    # the superflip is among the two-phase search's slowest 20-move states (seconds on one thread; more
    # beside other tests): the property is the length, so the time allowed is generous
    sol = solve(c, max_length=20, threads=1, timeout=120.0)
    assert sol.length == 20 and sol.target_met
    assert c.apply(sol.moves).is_solved


@pytest.mark.parametrize("scramble", ["R", "R U R' U'", "F2 B2 L2", "R U2 D' B D'", "L F' D2 R B' U2 L'"])
def test_hand_checked_scrambles_solve_within_their_length(tables_dir, scramble):
    c = Cube.from_moves(scramble)
    sol = solve(c, max_length=len(moves.parse(scramble)), threads=1)
    assert sol.target_met and sol.length <= len(moves.parse(scramble))
    assert c.apply(sol.moves).is_solved


def test_first_solution_mode(tables_dir):
    c = Cube.random(77)
    sol = solve(c, max_length=None, threads=2)
    assert sol.target_met and sol.max_length is None
    assert c.apply(sol.moves).is_solved


def test_timeout_returns_best_without_claiming_target(tables_dir):
    c = Cube.random(3)
    sol = solve(c, max_length=12, timeout=0.2, threads=2)
    assert sol.status == "timeout" and not sol.target_met
    assert sol.length > 12
    assert c.apply(sol.moves).is_solved
    assert sol.time_s < 2


def test_cancel_from_another_thread(tables_dir):
    token = CancelToken()
    threading.Timer(0.1, token.cancel).start()
    t0 = time.perf_counter()
    sol = solve(Cube.random(5), max_length=12, timeout=None, threads=1, cancel=token)
    assert time.perf_counter() - t0 < 2
    assert sol.status == "cancelled" and token.cancelled
    assert not sol.target_met


def test_deterministic_with_one_thread(tables_dir):
    c = Cube.random(99)
    assert solve(c, max_length=19, threads=1).moves == solve(c, max_length=19, threads=1).moves


def test_result_reports_both_metrics(tables_dir):
    sol = solve(Cube.from_moves("R U2"), max_length=2, threads=1)
    assert sol.moves == ("U2", "R'")
    assert (sol.length, sol.qtm) == (2, 3)
    assert str(sol) == "U2 R'"
    d = sol.to_dict()
    assert d["moves"] == "U2 R'" and d["qtm"] == 3 and d["status"] == "target_met"


def test_random_scramble_reaches_the_random_state(tables_dir):
    scramble = random_scramble(11)
    assert Cube.from_moves(scramble) == Cube.random(11)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"max_length": -1}, "max_length"),
        ({"timeout": -1}, "timeout"),
        ({"threads": 0}, "threads"),
        ({"max_length": "20"}, "max_length"),
        # past any machine integer: a ValueError naming the argument, not an OverflowError
        ({"threads": 2**70}, "threads must be an int in 1..1024"),
        ({"max_length": 2**70}, "max_length"),
        ({"preset": "\ud800"}, "preset"),
        ({"threads": 10**5000}, "an int of 16610 bits"),
    ],
)
def test_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        solve(Cube(), **kwargs)
    with pytest.raises(TypeError):
        solve("UUU")  # type: ignore[arg-type]


@pytest.mark.parametrize("call", ["max_length=12, timeout=None, threads=2", "optimal=True, timeout=None, threads=2"])
def test_ctrl_c_stops_a_long_search(tables_dir, call):
    import signal
    import subprocess
    import sys

    code = (
        "from manipla.cube import Cube, solve, tables\n"
        "tables.load(optimal=True, progress=False)\n"
        "print('ready', flush=True)\n"
        "try:\n"
        f"    solve(Cube.random(5), {call})\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
    )

    def default_sigint():
        # A child inherits ignored signals and the signal mask; start it as a
        # terminal would, whatever an earlier test left in this process.
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})

    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, preexec_fn=default_sigint)
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=60)  # normally ~0.1 s; slack for a loaded machine
    except subprocess.TimeoutExpired:
        status = open(f"/proc/{proc.pid}/status").read()
        proc.kill()
        pytest.fail(
            "Ctrl-C did not stop the search; child signal state:\n"
            + "\n".join(line for line in status.splitlines() if line.startswith("Sig"))
        )
    assert "interrupted" in out


def test_infinite_timeout_means_no_budget(tables_dir):
    sol = solve(Cube.random(4), max_length=20, timeout=float("inf"), threads=1)
    assert sol.target_met
    sol = solve(Cube.random(4), max_length=20, timeout=10**400, threads=1)  # too large for a float
    assert sol.target_met
    with pytest.raises(ValueError, match="timeout"):
        solve(Cube.random(4), timeout=float("nan"))
