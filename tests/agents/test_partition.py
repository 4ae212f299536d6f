"""A partition between two hosts: both sides go safe by themselves, and the link's return moves nothing.

Two network namespaces the test makes stand for two hosts, joined by a
virtual cable with private addresses (10.99.0.1 and 10.99.0.2). As across
real hosts, the system's groups are clients of one Zenoh router (`agents
router`), and each host starts its share (`agents run --groups`): the
router, the MP and the ECP on host A, the arm's process (EDP and force VSP)
on host B. The cable is cut mid-motion and joined again a while later (an
operator's state query from host A then reaches the EDP on host B: the
hosts are linked again, and the EDP still holds); then the MP is killed
(kill -9), and its ECP holds by itself.
The target is both sides safe within three deadlines (0.75 s here); a
heartbeat deadline alone gives one deadline plus a loop's lag.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from .faults import entries, first, joints, moved, system, write_system
from .netns import Namespace, namespaces_allowed
from .sockets import children

DEADLINE = 0.25
SAFE_WITHIN = 3 * DEADLINE
STILL = 2e-3  # rad: an arm told to hold settles within this of where it stood
ROUTER = "tcp/10.99.0.1:7447"


@pytest.fixture()
def hosts():
    reason = namespaces_allowed()
    if reason:
        pytest.skip(reason)
    made: list[Namespace] = []
    try:
        made += [Namespace(), Namespace()]
        made[0].link(made[1], "10.99.0.1/24", "10.99.0.2/24")
        yield made
    finally:
        for namespace in made:
            namespace.close()


# the launcher's and the router's own functions, as `agents run --groups` and `agents router` call
# them (those commands are tested in test_zenoh and test_tls): the CLI's imports take seconds here
SHARE = (
    "import json, sys; from pathlib import Path; from manipla.agents.launcher import run_zenoh; "
    "print(json.dumps(run_zenoh(Path(sys.argv[1]), 60.0, Path(sys.argv[2]), status=lambda _: None, "
    "only=sys.argv[3].split(','))))"
)
ASK = (
    "import json, sys; from pathlib import Path; from manipla.agents.status import load_settings, query_states; "
    "print(json.dumps(query_states(load_settings(Path(sys.argv[1])), timeout=10.0, expect=('edp1',))))"
)
ROUTE = (
    "import sys; from pathlib import Path; from manipla.agents.router import router_entries, run_router; "
    "run_router(router_entries(Path(sys.argv[1]), [sys.argv[2]]), [sys.argv[2]])"
)


def _python(host: Namespace, code: str, *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        host.inside(sys.executable, "-c", code, *args), stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True
    )


def _stop(process: subprocess.Popen) -> str:
    process.send_signal(signal.SIGTERM)
    try:
        out, _ = process.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        process.kill()
        out, _ = process.communicate()
    return out


def _process_of(launcher: subprocess.Popen, group: str) -> int:
    """The pid of the launcher's agent process for `group`."""
    for pid in children(launcher.pid):
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        if b"manipla.agents.process" in argv and argv[argv.index(b"manipla.agents.process") + 2] == group.encode():
            return pid
    raise AssertionError(f"no agent process for {group}")


def test_both_sides_of_a_partition_hold_and_the_link_coming_back_moves_nothing(hosts, tmp_path):
    a, b = hosts
    data = system(DEADLINE)
    data["agents"] = [s for s in data["agents"] if s["role"] != "UI"]
    data["zenoh"] = {"mode": "client", "connect": [ROUTER]}
    path = write_system(tmp_path, data)
    router = _python(a, ROUTE, str(path), ROUTER)
    assert router.stdout.readline().startswith("router listening on")
    arm = _python(b, SHARE, str(path), str(tmp_path / "b"), "cell")
    brains = _python(a, SHARE, str(path), str(tmp_path / "a"), "mp,ecp1")
    cell, mp, ecp = (tmp_path / "b" / "cell.jsonl", tmp_path / "a" / "mp.jsonl", tmp_path / "a" / "ecp1.jsonl")
    try:
        started = time.time()
        while not (len(q := joints(entries(cell))) > 1 and abs(q[-1][1] - q[0][1]).max() > 0.01):
            assert time.time() - started < 40 and brains.poll() is None and arm.poll() is None, "no motion"
            time.sleep(0.05)
        cut = time.time()
        a.run("ip", "link", "set", "veth0", "down")
        while not (
            first(entries(cell), "switch", agent="edp1", after="stopped")
            and first(entries(mp), "switch", agent="mp", after="safe")
        ):
            assert time.time() - cut < 5, "a side of the partition never went safe"
            time.sleep(0.02)
        time.sleep(0.5)
        joined = time.time()
        a.run("ip", "link", "set", "veth0", "up")
        asked = _python(a, ASK, str(tmp_path / "a"))  # an operator on host A asks the EDP on host B
        far = json.loads(asked.communicate(timeout=30)[0])["edp1"]
        time.sleep(0.5)  # what was queued meanwhile has arrived
        end = time.time()
        killed = time.time()  # and then the MP dies: its ECP holds by itself
        os.kill(_process_of(brains, "mp"), signal.SIGKILL)
        while not first(entries(ecp), "switch", agent="ecp1", after="orphaned"):
            assert time.time() - killed < 5, "the ECP never noticed its MP's death"
            time.sleep(0.02)
    finally:
        outs = {name: _stop(p) for name, p in (("brains", brains), ("arm", arm), ("router", router))}
    stopped = first(entries(cell), "switch", agent="edp1", after="stopped")
    safe = first(entries(mp), "switch", agent="mp", after="safe")
    assert cut < stopped["t"] <= cut + SAFE_WITHIN and cut < safe["t"] <= cut + SAFE_WITHIN
    assert first(entries(cell), "fault", agent="edp1", peer="ecp1")  # each side says why
    assert first(entries(mp), "fault", agent="mp", peer="edp1")
    assert first(entries(ecp), "switch", since=cut, agent="ecp1", after="hold")  # the MP's own side holds
    assert moved(entries(cell), stopped["t"] + 0.4, end) < STILL  # nothing moved since,
    assert moved(entries(cell), joined, end) < STILL  # the link's return included
    assert far["time"] > joined and (far["state"], far["behaviour"]) == ("active", "stopped")  # linked again
    lost = first(entries(ecp), "fault", agent="ecp1", peer="mp")
    assert killed < lost["t"] <= killed + DEADLINE  # its token vanished at once
    assert moved(entries(cell), end, time.time()) < STILL
    assert json.loads(outs["arm"]) == {"cell": 0} and json.loads(outs["brains"]) == {"mp": -9, "ecp1": 0}
