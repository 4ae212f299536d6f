"""Fault injection over Zenoh on loopback: SIGSTOP/SIGCONT of each role's process, and kill -9.

The test runs the system of faults.py (UI, MP, ECP, and the EDP with the
force VSP in the arm's process "cell") and hits its processes one after the
other, in an order where every hit process still has a watcher that has
not lost it yet: who notices, how soon, and that the arm holds. (A watcher
notices a peer once, so one run cannot also kill each role after stopping
it: kill -9 of the EDP's process is in test_zenoh, of the MP in
test_partition, of the launcher in test_launcher_death; the MP's and the
ECP's deaths mid-motion in-process in test_supervision.) Deadlines
are 0.25 s and a watcher must react within DEADLINE + SLACK: a heartbeat
goes every 0.05 s, so silence is seen at most one deadline after the hit,
and SLACK is what a watcher's own loop may lag on a loaded two-core machine
(overruns of up to 0.07 s were seen there in normal running at load 4).
"""

import signal
import time

import pytest

from .faults import Processes, entries, first, moved, system, write_system

DEADLINE = 0.25
SLACK = 0.25
FROZEN = 0.7  # s a stopped process stays stopped: well past every deadline
STILL = 2e-3  # rad: an arm told to hold settles within this of where it stood
MIDWAY = 0.02  # rad an arm stopped mid-motion may travel on: it was moving at up to 0.25 rad/s,
# its targets leading it; braking, it overshot the hold point by up to 0.0105 rad
# and came back (a jump onto targets that ran on would be 0.06 rad and stay)


@pytest.fixture()
def run(tmp_path):
    processes = Processes(write_system(tmp_path, system(DEADLINE)), tmp_path)
    try:
        processes.wait_until_moving()
        yield processes
    finally:
        processes.close()


def _seen(run: Processes, watcher_group: str, agent: str, peer: str, hit_at: float) -> dict:
    """The watcher's fault for the peer, asserted to come after the hit and within the bound."""
    fault = first(run.entries(watcher_group), "fault", agent=agent, peer=peer)
    assert fault is not None, f"{agent} never noticed {peer}"
    assert hit_at <= fault["t"] <= hit_at + DEADLINE + SLACK, f"{agent} saw {peer} {fault['t'] - hit_at:.3f} s after"
    return fault


def _no_burst(run: Processes, group: str, resumed: float, agents: int) -> None:
    """After SIGCONT the loop skipped what it missed: an overrun logged, and no more messages in
    the next 0.2 s than its agents send in 0.2 s (heartbeats and, at 500 Hz, the rest)."""
    log = run.entries(group)
    overrun = first(log, "overrun", since=resumed)
    assert overrun is not None and overrun["skipped"] >= 0.8 * FROZEN / 0.002
    sent = sum(e["kind"] == "message" and resumed <= e["t"] < resumed + 0.2 for e in log)
    assert sent <= agents * (0.2 / 0.002 + 0.2 / 0.05 + 2)


def _freeze(run: Processes, group: str) -> tuple[float, float]:
    stopped = run.signal(group, signal.SIGSTOP)
    time.sleep(FROZEN)
    return stopped, run.signal(group, signal.SIGCONT)


def test_a_stopped_or_killed_process_of_each_role_is_noticed_and_nothing_moves_after_it_continues(run):
    # the UI, stopped, then killed: nobody depends on it; the arm goes on as if nothing happened
    stopped, resumed = _freeze(run, "ui")
    time.sleep(0.3)
    killed = run.signal("ui", signal.SIGKILL)
    time.sleep(0.3)
    assert moved(run.entries("cell"), stopped, killed + 0.3) > 5 * STILL  # it kept going (slower when loops skip)
    assert not any(first(run.entries(g), "fault") for g in ("mp", "ecp1", "cell"))
    assert run.procs["ui"].wait(timeout=5) == -signal.SIGKILL
    # the arm's process (EDP and VSP) mid-motion: the MP goes safe and the ECP holds; continued,
    # the EDP takes the MP's hold, not the ECP's targets that ran on until the hold reached the ECP
    stopped, resumed = _freeze(run, "cell")
    time.sleep(0.4)
    safe = min(_seen(run, "mp", "mp", peer, stopped)["t"] for peer in ("edp1", "force1"))
    assert first(run.entries("mp"), "switch", agent="mp", after="safe")["t"] == safe
    assert first(run.entries("ecp1"), "switch", since=stopped, agent="ecp1", after="hold")
    assert first(run.entries("cell"), "switch", since=resumed, agent="edp1", after="stopped")
    assert not first(run.entries("cell"), "fault", agent="edp1")  # its own stop is not its ECP's silence
    _no_burst(run, "cell", resumed, agents=2)
    held = time.time()
    assert moved(run.entries("cell"), stopped, held) < MIDWAY
    # the ECP: the MP and the EDP (already holding) count it lost
    stopped, resumed = _freeze(run, "ecp1")
    time.sleep(0.4)
    _seen(run, "cell", "edp1", "ecp1", stopped)
    _seen(run, "mp", "mp", "ecp1", stopped)
    assert not first(run.entries("ecp1"), "fault", agent="ecp1")  # nor is the ECP's the MP's
    _no_burst(run, "ecp1", resumed, agents=1)
    # the MP: its ECP holds by itself
    stopped, resumed = _freeze(run, "mp")
    time.sleep(0.4)
    orphaned = _seen(run, "ecp1", "ecp1", "mp", stopped)
    assert first(run.entries("ecp1"), "switch", agent="ecp1", after="orphaned")["t"] == orphaned["t"]
    _no_burst(run, "mp", resumed, agents=1)
    end = time.time()
    assert moved(run.entries("cell"), held, end) < STILL  # nothing has moved since
    assert not first(run.entries("ecp1"), "message", since=orphaned["t"] + 0.05, topic="edp1/target")


def test_the_log_reader_leaves_out_a_line_still_being_written(tmp_path):
    path = tmp_path / "x.jsonl"
    path.write_text('{"t": 1, "kind": "note"}\n{"t": 2, "ki')
    assert entries(path) == [{"t": 1, "kind": "note"}]
