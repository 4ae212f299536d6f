"""Asking a running Zenoh system: every agent's state snapshot, or a request to one agent.

The launcher writes how to reach its system to `<log dir>/zenoh.json` (the
agents' session settings), so `manipla agents status` finds a run by its
log folder; `--connect` names an endpoint instead. In-process the same
snapshot is a direct call (System.snapshot).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from .messages import Message, encode
from .zenoh_settings import ZenohSettings

SETTINGS_FILE = "zenoh.json"


def save_settings(settings: ZenohSettings, log_dir: Path) -> None:
    (log_dir / SETTINGS_FILE).write_text(json.dumps(
        {"mode": settings.mode, "connect": list(settings.connect), "prefix": settings.prefix}))


def load_settings(log_dir: Path) -> ZenohSettings:
    path = log_dir / SETTINGS_FILE
    if not path.is_file():
        raise ValueError(f"no running Zenoh system recorded in {log_dir} (no {SETTINGS_FILE}); "
                         "start one with --transport zenoh, or give --connect")
    return ZenohSettings.parse(json.loads(path.read_text()))


def _open(settings: ZenohSettings):
    from .zenoh_transport import ZenohTransport, settings_config

    return ZenohTransport(settings_config(ZenohSettings(settings.mode, (), settings.connect, settings.prefix)),
                          prefix=settings.prefix)   # an operator listens nowhere


def query_states(settings: ZenohSettings, timeout: float = 2.0, expect=(), settle: float = 0.3) -> dict[str, dict]:
    """Every agent's snapshot that answers within timeout; with `expect`, ask again (until
    timeout) while one of those is missing — a session just opened may not see every queryable yet."""
    transport = _open(settings)
    states: dict[str, dict] = {}
    try:
        time.sleep(settle)  # let the new session learn the routes to the queryables
        deadline = time.time() + timeout
        while True:
            for reply in transport.session.get(f"{settings.prefix}/agent/*/state", timeout=max(0.1, deadline - time.time())):
                if reply.ok is not None:
                    snapshot = json.loads(reply.ok.payload.to_bytes())
                    states[snapshot["agent"]] = snapshot
            if not set(expect) - set(states) or time.time() >= deadline:
                return states
            time.sleep(0.1)
    finally:
        transport.close()


def request(settings: ZenohSettings, agent: str, message: Message, timeout: float = 2.0,
            settle: float = 0.3) -> str:
    """Hand `message` to `agent` on its `<agent>/request` topic; its answer, or why none came."""
    transport = _open(settings)
    try:
        time.sleep(settle)
        topic = f"{agent}/request"
        data = encode("operator", topic, time.time_ns(), time.time(), message)  # seq: always the newest
        for reply in transport.session.get(f"{settings.prefix}/agent/{agent}/request", payload=data, timeout=timeout):
            if reply.ok is not None:
                return reply.ok.payload.to_bytes().decode()
        return f"no answer from {agent} within {timeout:.1f} s"
    finally:
        transport.close()


def table(states: dict[str, dict]) -> str:
    """One row per agent: role, state, behaviour, last sequence number sent and received."""
    rows = [f"{'agent':<10} {'role':<4} {'state':<10} {'behaviour':<12} {'sent':>7}  received (topic #last)"]
    for name, s in sorted(states.items()):
        received = ", ".join(f"{key.split(' ', 1)[1]} #{seq}" for key, seq in sorted(s["received_seq"].items()))
        rows.append(f"{name:<10} {s['role']:<4} {s['state']:<10} {s['behaviour'] or '-':<12} "
                    f"{s['sent_seq']:>7}  {received or '-'}")
    return "\n".join(rows)
