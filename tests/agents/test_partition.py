"""A partition between two hosts: both sides go safe by themselves, and the link's return moves nothing.

Two network namespaces the test makes stand for two hosts, joined by a
virtual cable with private addresses (10.99.0.1 and 10.99.0.2). As across
real hosts, the system's groups are clients of one Zenoh router (`agents
router`), and each host starts its share with `agents run --groups`: the
router, the MP and the ECP on host A, the arm's process (EDP and force VSP)
on host B. The cable is cut mid-motion and joined again a while later.
The target is both sides safe within three deadlines (0.75 s here); a
heartbeat deadline alone gives one deadline plus a loop's lag.
"""

import json
import signal
import subprocess
import sys
import time

import pytest

from .faults import entries, first, joints, moved, system, write_system
from .netns import Namespace, namespaces_allowed
from .sockets import ESTABLISHED, children, sockets

DEADLINE = 0.25
SAFE_WITHIN = 3 * DEADLINE
STILL = 2e-3        # rad: an arm told to hold settles within this of where it stood
ROUTER = "tcp/10.99.0.1:7447"


@pytest.fixture()
def hosts():
    reason = namespaces_allowed()
    if reason:
        pytest.skip(reason)
    a, b = Namespace(), Namespace()
    try:
        a.link(b, "10.99.0.1/24", "10.99.0.2/24")
        yield a, b
    finally:
        a.close()
        b.close()


def _manipla(host: Namespace, *args: str) -> subprocess.Popen:
    return subprocess.Popen(host.inside(sys.executable, "-m", "manipla.cli", *args), stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)


def _stop(process: subprocess.Popen) -> str:
    process.send_signal(signal.SIGTERM)
    try:
        out, _ = process.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        process.kill()
        out, _ = process.communicate()
    return out


def _linked_to_router(launcher: subprocess.Popen) -> bool:
    """Whether the launcher's agent process has its link to the router up."""
    return any(s.state == ESTABLISHED and str(s.remote[0]) == "10.99.0.1" and s.remote[1] == 7447
               for pid in children(launcher.pid) for s in sockets(pid))


def test_both_sides_of_a_partition_hold_and_the_link_coming_back_moves_nothing(hosts, tmp_path):
    a, b = hosts
    data = system(DEADLINE)
    data["agents"] = [s for s in data["agents"] if s["role"] != "UI"]
    data["zenoh"] = {"mode": "client", "connect": [ROUTER]}
    path = write_system(tmp_path, data)
    router = _manipla(a, "agents", "router", str(path), "--listen", ROUTER)
    assert router.stdout.readline().startswith("router listening on")
    share = ["agents", "run", str(path), "--transport", "zenoh", "--duration", "60", "--json"]
    arm = _manipla(b, *share, "--groups", "cell", "--log-dir", str(tmp_path / "b"))
    brains = _manipla(a, *share, "--groups", "mp,ecp1", "--log-dir", str(tmp_path / "a"))
    cell, mp, ecp = (tmp_path / "b" / "cell.jsonl", tmp_path / "a" / "mp.jsonl", tmp_path / "a" / "ecp1.jsonl")
    try:
        started = time.time()
        while not (len(q := joints(entries(cell))) > 1 and abs(q[-1][1] - q[0][1]).max() > 0.01):
            assert time.time() - started < 40 and brains.poll() is None and arm.poll() is None, "no motion"
            time.sleep(0.05)
        cut = time.time()
        a.run("ip", "link", "set", "veth0", "down")
        while not (first(entries(cell), "switch", agent="edp1", after="stopped")
                   and first(entries(mp), "switch", agent="mp", after="safe")):
            assert time.time() - cut < 5, "a side of the partition never went safe"
            time.sleep(0.02)
        time.sleep(0.5)
        joined = time.time()
        a.run("ip", "link", "set", "veth0", "up")
        while not _linked_to_router(arm):             # the arm's host reconnects (or kept its link)
            assert time.time() - joined < 15, "the arm's host never linked to the router again"
            time.sleep(0.1)
        time.sleep(1.0)                               # what was queued meanwhile has arrived
        end = time.time()
    finally:
        outs = {name: _stop(p) for name, p in (("brains", brains), ("arm", arm), ("router", router))}
    stopped = first(entries(cell), "switch", agent="edp1", after="stopped")
    safe = first(entries(mp), "switch", agent="mp", after="safe")
    assert cut < stopped["t"] <= cut + SAFE_WITHIN and cut < safe["t"] <= cut + SAFE_WITHIN
    assert first(entries(cell), "fault", agent="edp1", peer="ecp1")              # each side says why
    assert first(entries(mp), "fault", agent="mp", peer="edp1")
    assert first(entries(ecp), "switch", since=cut, agent="ecp1", after="hold")  # the MP's own side holds
    assert moved(entries(cell), stopped["t"] + 0.4, end) < STILL                # nothing moved since,
    assert moved(entries(cell), joined, end) < STILL                            # the link's return included
    assert json.loads(outs["arm"])["exit_codes"] == {"cell": 0}
    assert json.loads(outs["brains"])["exit_codes"] == {"mp": 0, "ecp1": 0}
