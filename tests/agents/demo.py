"""The shipped dual-arm system, loaded for tests and adjusted per test."""

import copy
from pathlib import Path

from manipla.agents.launcher import load_system

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "examples" / "agents" / "dual_arm_push.yaml"


def demo(drop=("camera",), **args) -> dict:
    """The demo's system data without the agents in `drop`; `args` updates agents' kernel args."""
    data = copy.deepcopy(load_system(DEMO))
    data["agents"] = [a for a in data["agents"] if a["name"] not in drop]
    for agent in data["agents"]:
        agent.setdefault("args", {}).update(args.get(agent["name"], {}))
    return data
