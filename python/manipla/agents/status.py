"""Asking a running Zenoh system: every agent's state snapshot, or a request to one agent.

The launcher writes how to reach its system to `<log dir>/zenoh.json` (the
agents' session settings, with the TLS files and access control when the
system has them, and the system file's path), so `manipla agents status`
and `manipla view --live` find a run by its log folder; `--connect` names
an endpoint instead, `--system` a system file whose zenoh section says how
(another host's system on TLS: the operator's session presents the
`operator` certificate). In-process the same snapshot is a direct call
(System.snapshot).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, replace
from pathlib import Path

from .messages import Message, encode, new_session
from .zenoh_settings import ZenohSettings
from .zenoh_tls import OPERATOR

SETTINGS_FILE = "zenoh.json"


@dataclass(frozen=True)
class Reach:
    """How an operator's session reaches a running system: where, as whom, under which rules."""

    settings: ZenohSettings
    access: dict | None = None  # the system's access control, with TLS


def save_settings(
    settings: ZenohSettings, log_dir: Path, access: dict | None = None, system: Path | None = None
) -> None:
    """Record how to reach the run (and, with `system`, which system file it runs: the live viewer
    attaches only to a run of the file it was given)."""
    (log_dir / SETTINGS_FILE).write_text(
        json.dumps(
            {
                **settings.to_json(),
                **({} if access is None else {"access_control": access}),
                **({} if system is None else {"system": str(system.resolve())}),
            }
        )
    )


def load_settings(log_dir: Path) -> Reach:
    path = log_dir / SETTINGS_FILE
    if not path.is_file():
        raise ValueError(
            f"no running Zenoh system recorded in {log_dir} (no {SETTINGS_FILE}); "
            "start one with --transport zenoh, or give --connect or --system"
        )
    saved = json.loads(path.read_text())
    return operator(
        ZenohSettings.parse({k: v for k, v in saved.items() if k not in ("access_control", "system")}),
        saved.get("access_control"),
    )


def operator(settings: ZenohSettings, access: dict | None = None) -> Reach:
    """An operator's reach: it listens nowhere and, with TLS, is the `operator`."""
    return Reach(replace(settings, listen=(), identity=OPERATOR if settings.tls is not None else ""), access)


def _open(reach: Reach):
    from .zenoh_transport import ZenohTransport, settings_config

    if reach.settings.tls is not None:
        reach.settings.tls.check(OPERATOR)
    return ZenohTransport(settings_config(reach.settings, reach.access), prefix=reach.settings.prefix)


def query_states(reach: Reach, timeout: float = 2.0, expect=(), settle: float = 0.3) -> dict[str, dict]:
    """Every agent's snapshot that answers within timeout; with `expect`, ask again (until
    timeout) while one of those is missing — a session just opened may not see every queryable yet."""
    transport, prefix = _open(reach), reach.settings.prefix
    states: dict[str, dict] = {}
    try:
        time.sleep(settle)  # let the new session learn the routes to the queryables
        deadline = time.time() + timeout
        while True:
            for reply in transport.session.get(f"{prefix}/agent/*/state", timeout=max(0.1, deadline - time.time())):
                if reply.ok is not None:
                    snapshot = json.loads(reply.ok.payload.to_bytes())
                    states[snapshot["agent"]] = snapshot
            if not set(expect) - set(states) or time.time() >= deadline:
                return states
            time.sleep(0.1)
    finally:
        transport.close()


def request(reach: Reach, agent: str, message: Message, timeout: float = 2.0, settle: float = 0.3) -> str:
    """Hand `message` to `agent` on its `<agent>/request` topic; its answer, or why none came."""
    transport = _open(reach)
    try:
        time.sleep(settle)
        topic = f"{agent}/request"
        data = encode(OPERATOR, topic, 1, time.time(), message, new_session())  # each request a session of its own
        for reply in transport.session.get(
            f"{reach.settings.prefix}/agent/{agent}/request", payload=data, timeout=timeout
        ):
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
        rows.append(
            f"{name:<10} {s['role']:<4} {s['state']:<10} {s['behaviour'] or '-':<12} "
            f"{s['sent_seq']:>7}  {received or '-'}"
        )
    return "\n".join(rows)
