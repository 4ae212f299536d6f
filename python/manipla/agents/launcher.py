"""System files and the launcher: which agents, which kernels, which transport.

A system file (YAML) lists agents with a role, a kernel factory
("module:function") and its arguments. In-process, the launcher builds a
System and runs it lock-stepped. With Zenoh, it opens a peer session on a
loopback port and starts one process per agent (`python -m
manipla.agents.process`), shows their states from their heartbeats, and on
Ctrl-C (or at the end) stops them cleanly; each writes its own run log.
"""

from __future__ import annotations

import importlib
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import yaml

from .agent import Agent, Kernel, Role
from .messages import decode
from .system import System


class SystemFileError(ValueError):
    """A system file that cannot be used: the message names the agent and field."""


def load_system(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise SystemFileError(f"system file not found: {path}")
    data = yaml.safe_load(path.read_text()) or {}
    agents = data.get("agents")
    if not isinstance(agents, list) or not agents:
        raise SystemFileError(f"{path.name}: 'agents' must be a non-empty list")
    for i, spec in enumerate(agents):
        for key in ("name", "role", "kernel"):
            if key not in spec:
                raise SystemFileError(f"{path.name}: agents[{i}] has no {key!r}")
        if spec["role"] not in Role.__members__:
            raise SystemFileError(f"{path.name}: agents[{i}].role {spec['role']!r} is not one of "
                                  f"{', '.join(Role.__members__)}")
    return data


def build_agent(spec: dict) -> Agent:
    module, _, function = spec["kernel"].partition(":")
    try:
        factory = getattr(importlib.import_module(module), function)
    except (ImportError, AttributeError) as exc:
        raise SystemFileError(f"agent {spec['name']}: kernel {spec['kernel']!r} not found ({exc})") from None
    kernel = factory(**spec.get("args", {}))
    if not isinstance(kernel, Kernel):
        raise SystemFileError(f"agent {spec['name']}: {spec['kernel']} did not return a Kernel")
    return Agent(spec["name"], Role[spec["role"]], kernel, period=float(spec.get("period", 0.001)))


def run_in_process(data: dict, duration: float, log_path: Path | None = None) -> System:
    system = System([build_agent(s) for s in data["agents"]], cycle=float(data.get("cycle", 0.001)),
                    log_path=log_path)
    system.start()
    system.run(duration)
    system.stop()
    return system


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_zenoh(system_file: Path, duration: float, log_dir: Path, status=print) -> dict[str, int]:
    """One process per agent on loopback; returns each process's exit code."""
    from .zenoh_transport import ZenohTransport, session_config

    data = load_system(system_file)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    hub = ZenohTransport(session_config(listen=[endpoint]))
    states: dict[str, str] = {}
    def on_heartbeat(raw: bytes) -> None:
        envelope, beat = decode(raw)
        states[envelope.sender] = beat.state

    hub.subscribe("heartbeat/*", on_heartbeat)
    log_dir.mkdir(parents=True, exist_ok=True)
    children = {s["name"]: subprocess.Popen(
        [sys.executable, "-m", "manipla.agents.process", str(system_file), s["name"],
         "--connect", endpoint, "--duration", str(duration), "--log", str(log_dir / f"{s['name']}.jsonl")])
        for s in data["agents"]}
    try:
        deadline = time.time() + duration + 10
        while any(c.poll() is None for c in children.values()) and time.time() < deadline:
            time.sleep(0.2)
            hub.deliver()
            status("  ".join(f"{n}: {states.get(n, 'starting')}" for n in children))
    except KeyboardInterrupt:
        status("stopping agents…")
    finally:
        for child in children.values():
            if child.poll() is None:
                child.send_signal(signal.SIGTERM)
        for child in children.values():
            try:
                child.wait(timeout=5)
            except subprocess.TimeoutExpired:
                child.kill()
        hub.close()
    return {n: c.returncode for n, c in children.items()}
