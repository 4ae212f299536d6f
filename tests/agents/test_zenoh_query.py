"""State queries and requests over Zenoh, against agents in their own processes."""

import subprocess
import time
from pathlib import Path

from manipla.agents import Command
from manipla.agents.launcher import free_port, process_argv
from manipla.agents.status import operator, query_states, request
from manipla.agents.zenoh_settings import ZenohSettings
from manipla.agents.zenoh_transport import ZenohTransport, settings_config

ROOT = Path(__file__).resolve().parents[2]
SYSTEM = ROOT / "examples" / "agents" / "supervised_arm.yaml"  # mp, ecp1, edp1


def test_every_agent_answers_a_state_query(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    sessions = ZenohSettings().sessions(free_port, ["mp", "ecp1", "edp1"])
    hub = ZenohTransport(settings_config(sessions.launcher))
    agents = operator(sessions.operator)
    procs = [
        subprocess.Popen(process_argv(SYSTEM, name, sessions.groups[name], 20, tmp_path / f"{name}.jsonl"))
        for name in ("mp", "ecp1", "edp1")
    ]
    try:
        states, deadline = {}, time.time() + 40
        while time.time() < deadline:  # until each is up, the EDP has taken orders and the MP a heartbeat
            states = query_states(agents, timeout=2.0, expect=("mp", "ecp1", "edp1"))
            if (
                len(states) == 3
                and states["edp1"]["received_seq"].get("ecp1 edp1/target", 0) > 0
                and states["mp"]["received_seq"].get("edp1 heartbeat/edp1", 0) > 0
            ):
                break
            time.sleep(0.5)
        assert set(states) == {"mp", "ecp1", "edp1"}
        assert {n: s["state"] for n, s in states.items()} == {"mp": "active", "ecp1": "active", "edp1": "active"}
        assert states["mp"]["behaviour"] == "supervise" and states["edp1"]["behaviour"] == "servo"
        assert states["ecp1"]["behaviour"] in ("ramp", "hold") and states["ecp1"]["sent_seq"] > 0
        assert states["edp1"]["received_seq"]["ecp1 edp1/target"] > 0  # the ECP's orders reached it
        assert states["mp"]["received_seq"]["edp1 heartbeat/edp1"] > 0
        # A request goes through the same queryables; the ECP takes no requests and says so.
        assert request(agents, "ecp1", Command("stop")).startswith("rejected")
        assert request(agents, "nobody", Command("stop"), timeout=0.5).startswith("no answer")
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        hub.close()
    assert all(p.returncode == 0 for p in procs)  # SIGTERM is an orderly stop
