"""The launcher's death stops its agent processes: none is left running without it."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from .sockets import children

ROOT = Path(__file__).resolve().parents[2]
SYSTEM = ROOT / "examples" / "agents" / "supervised_arm.yaml"


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().split(")")[-1].split()[0] != "Z"  # a zombie has stopped
    except FileNotFoundError:
        return False


def test_killing_the_launcher_stops_every_agent_process(tmp_path):
    launcher = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "from manipla.cli import main; raise SystemExit(main())",
            "agents",
            "run",
            str(SYSTEM),
            "--transport",
            "zenoh",
            "--duration",
            "60",
            "--log-dir",
            str(tmp_path),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    agents: list[int] = []
    try:
        deadline = time.time() + 30
        while time.time() < deadline and len(agents) < 1:
            time.sleep(0.2)
            agents = children(launcher.pid)
        assert agents, "the launcher started no agent process"
        time.sleep(1.0)
        os.kill(launcher.pid, signal.SIGKILL)  # no chance to stop them itself
        launcher.wait()
        deadline = time.time() + 10
        while time.time() < deadline and any(_alive(pid) for pid in agents):
            time.sleep(0.1)
        assert not any(_alive(pid) for pid in agents)
    finally:
        launcher.kill()
        for pid in agents:
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
