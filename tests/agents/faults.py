"""A system of agent processes to inject faults into: each process group started on its own, so
a test can stop, continue or kill any one of them, then read what every process logged.

The system has every role: a UI, an MP supervising an ECP, the ECP (watching
the MP), an EDP (watching the ECP) and the force VSP beside it in the process
of the arm it senses (the group "cell"). The ECP ramps the arm slowly, so the
arm is still on its way seconds after it starts.
"""

from __future__ import annotations

import base64
import json
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import yaml

from manipla.agents import decode
from manipla.agents.launcher import free_port, process_argv
from manipla.agents.zenoh_settings import ZenohSettings
from manipla.agents.zenoh_transport import ZenohTransport, settings_config

Q0, GOAL, SPEED = [0.0, 1.0, -1.5, 0.5, 0.0], [1.2, 1.2, -1.2, 0.3, 0.2], 0.25  # 4.8 s on the way
GROUPS = ("ui", "mp", "ecp1", "cell")


def system(deadline: float) -> dict:
    """The system data, every watcher on heartbeat deadline `deadline` (s)."""
    return {
        "cycle_s": 0.002,
        "world": {"arms": [{"name": "edp1", "robot": "irp6_5dof", "q0_rad": Q0}]},
        "agents": [
            {
                "name": "ui",
                "role": "UI",
                "kernel": "manipla.agents.ui:ui",
                "period_s": 0.01,
                "args": {"me": "ui", "mp": "mp", "deadline": deadline},
            },
            {
                "name": "mp",
                "role": "MP",
                "kernel": "manipla.agents.kernels:supervisor",
                "period_s": 0.002,
                "args": {"watch": ["ecp1", "edp1", "force1"], "deadline": deadline, "task": "reach"},
            },
            {
                "name": "ecp1",
                "role": "ECP",
                "kernel": "manipla.agents.kernels:joint_mover",
                "period_s": 0.002,
                "args": {"edp": "edp1", "goal": GOAL, "speed": SPEED, "mp": "mp", "deadline": deadline},
            },
            {
                "name": "edp1",
                "role": "EDP",
                "kernel": "manipla.agents.kernels:mujoco_edp",
                "period_s": 0.002,
                "process": "cell",
                "args": {"name": "edp1", "period": 0.002, "ecp": "ecp1", "deadline": deadline},
            },
            {
                "name": "force1",
                "role": "VSP",
                "kernel": "manipla.agents.vsp:force_vsp",
                "period_s": 0.002,
                "process": "cell",
                "args": {"me": "force1", "arm": "edp1"},
            },
        ],
    }


def write_system(folder: Path, data: dict) -> Path:
    path = folder / "faults.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def entries(path: Path) -> list[dict]:
    """A process's log so far (a last line still being written is left out)."""
    if not path.exists():
        return []
    out = []
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except ValueError:
            pass
    return out


class Processes:
    """One OS process per group, on the loopback mesh the launcher would make, started by the
    test rather than a launcher so each can be signalled."""

    def __init__(self, system_file: Path, folder: Path, groups=GROUPS, duration: float = 60.0):
        self.logs = {g: folder / f"{g}.jsonl" for g in groups}
        mesh = ZenohSettings().sessions(free_port, list(groups))
        self.hub = ZenohTransport(settings_config(mesh.launcher))  # the launcher's place in the mesh
        self.procs = {
            g: subprocess.Popen(process_argv(system_file, g, mesh.groups[g], duration, self.logs[g])) for g in groups
        }

    def wait_until_moving(self, edp_group: str = "cell", seconds: float = 40.0) -> None:
        """Until the arm has moved off its start (every process up and the ECP ramping)."""
        started = time.time()
        while True:
            q = joints(entries(self.logs[edp_group]))
            if len(q) and np.abs(q[-1][1] - q[0][1]).max() > 0.01:
                return
            assert time.time() - started < seconds, "the arm never started moving"
            for g, p in self.procs.items():
                assert p.poll() is None, f"process {g} ended with {p.returncode} before the arm moved"
            time.sleep(0.05)

    def signal(self, group: str, sig: signal.Signals) -> float:
        """Send sig to the group's process; the time it was sent (the agents' clock)."""
        now = time.time()
        self.procs[group].send_signal(sig)
        return now

    def entries(self, group: str) -> list[dict]:
        return entries(self.logs[group])

    def close(self) -> None:
        for p in self.procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGCONT)
                p.send_signal(signal.SIGTERM)
        for p in self.procs.values():
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        self.hub.close()


def joints(log: list[dict], edp: str = "edp1") -> list[tuple[float, np.ndarray]]:
    """(time, joint positions) of every state the EDP published."""
    out = []
    for e in log:
        if e["kind"] == "message" and e["topic"] == f"{edp}/state":
            out.append((e["t"], np.asarray(decode(base64.b64decode(e["data"]))[1].q)))
    return out


def moved(log: list[dict], since: float, until: float = float("inf")) -> float:
    """The most any joint moved (rad) from where it was at `since` (its last state then) up to `until`."""
    q = joints(log)
    before = [x for t, x in q if t <= since]
    after = [x for t, x in q if since < t <= until]
    assert before and after, f"the EDP published no state around {since} or none up to {until}"
    return float(max(np.abs(x - before[-1]).max() for x in after))


def first(log: list[dict], kind: str, since: float = -float("inf"), **fields) -> dict | None:
    """The first entry of `kind` at or after `since` whose fields have the values given."""
    return next(
        (e for e in log if e["kind"] == kind and e["t"] >= since and all(e.get(k) == v for k, v in fields.items())),
        None,
    )
