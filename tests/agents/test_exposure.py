"""Nothing listens or connects beyond loopback unless the system file says so.

The run's sockets are read from /proc while it runs (the launcher is this
test's process, the agent processes its children). The one socket on
another address that a test opens — to show the reader sees it — is bound
inside a network namespace the test makes for it, never on this host's
interfaces.
"""

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from manipla.agents.launcher import run_zenoh

from .netns import namespaces_allowed, own_namespace
from .sockets import beyond_loopback, children, sockets

ROOT = Path(__file__).resolve().parents[2]
SYSTEM = ROOT / "examples" / "agents" / "supervised_arm.yaml"  # mp, ecp1, edp1: no zenoh section


def test_the_reader_sees_a_listener_on_every_interface_inside_its_own_namespace():
    reason = namespaces_allowed()
    if reason:
        pytest.skip(reason)
    listener = subprocess.Popen(
        own_namespace(
            sys.executable,
            "-c",
            "import socket, sys, time; s = socket.socket(); s.bind(('0.0.0.0', 0)); "
            "s.listen(); print('up', flush=True); time.sleep(30)",
        ),
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert listener.stdout.readline() == "up\n"
        (bad,) = beyond_loopback([listener.pid])  # sh exec'd python: the same pid
        assert bad.listening and str(bad.local[0]) == "0.0.0.0" and bad.protocol == "tcp"
    finally:
        listener.kill()
        listener.wait()


def test_the_reader_sees_a_loopback_listener_and_passes_it():
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        mine = [x for x in sockets(os.getpid()) if x.local[1] == port]
        assert len(mine) == 1 and mine[0].listening and str(mine[0].local[0]) == "127.0.0.1"
        assert mine[0] not in beyond_loopback([os.getpid()])


def test_a_default_run_listens_and_connects_on_loopback_only(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    announced: list[str] = []
    codes: dict = {}
    run = threading.Thread(
        target=lambda: codes.update(
            run_zenoh(SYSTEM, duration=4.0, log_dir=tmp_path, status=lambda _: None, on_listen=announced.extend)
        )
    )
    run.start()
    seen, bad = set(), []
    while run.is_alive():
        family = [os.getpid(), *children(os.getpid())]
        family += [g for c in family[1:] for g in children(c)]
        for s in (x for pid in family for x in sockets(pid)):
            if s.listening:
                seen.add(f"tcp/{s.local[0]}:{s.local[1]}")
        bad += beyond_loopback(family)
        time.sleep(0.1)
    run.join()
    assert codes == {"mp": 0, "ecp1": 0, "edp1": 0}
    assert not bad, "\n".join(map(str, bad))
    assert len(announced) == 4 and all(e.startswith("tcp/127.0.0.1:") for e in announced)  # launcher + 3
    assert seen <= set(announced) and len(seen) == 4  # each announced listener was seen, nothing else


def test_a_default_run_works_in_a_namespace_with_only_loopback(tmp_path):
    reason = namespaces_allowed()
    if reason:
        pytest.skip(reason)
    # 10 s of run: the processes each import MuJoCo and Pinocchio (about 3 s of CPU each) on two cores
    # before the arm ramps to its goal; 5 s once left the arm short of its goal in a fresh checkout
    done = subprocess.run(
        own_namespace(
            str(Path(sys.executable).with_name("manipla")),
            "agents",
            "run",
            str(SYSTEM),
            "--transport",
            "zenoh",
            "--duration",
            "10",
            "--json",
            "--log-dir",
            str(tmp_path),
        ),
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["exit_codes"] == {"mp": 0, "ecp1": 0, "edp1": 0} and not summary["faults"]
    ecp = [json.loads(x) for x in (tmp_path / "ecp1.jsonl").read_text().splitlines()]
    assert any(e["kind"] == "switch" and e["after"] == "hold" for e in ecp)  # the arm reached its goal
