"""An agents run log in the viewer: the arms moving as their EDPs reported, and what every agent
was doing.

The log's system header (`launcher.build_system` writes it first) holds
the world section, so the cell is built as the run built it
(`sim.World.from_spec`: the arms' MJCF files at their bases, the blocks
and objects where they started); each arm follows the joint states its
EDP published on `<arm>/state` (JointState or EffectorState, the latest
one at or before the time shown). The timeline's steps are the MP's
behaviour switches (every agent's, where no MP is in the log); the panel
gives each agent's lifecycle state and behaviour, the last wrench on each
topic that carries one, and the UI's latest note.
"""

from __future__ import annotations

import base64
import bisect
from typing import TYPE_CHECKING

import numpy as np

from .mjscene import MujocoScene
from .timeline import Step

if TYPE_CHECKING:  # the simulation is imported only for a log with a world
    from manipla.sim import World


def _messages(entries: list[dict]):
    """(t, topic, body) of every message entry whose envelope the log holds and decodes."""
    from manipla.agents.messages import MessageError, decode

    for e in entries:
        if e["kind"] != "message" or "data" not in e:
            continue
        try:
            _, body = decode(base64.b64decode(e["data"], validate=True))
        except (MessageError, ValueError):
            continue
        yield float(e["t"]), e["topic"], body


class _Series:
    """Values at times; `at(t)` is the latest at or before t (the first one before it starts)."""

    def __init__(self):
        self.t: list[float] = []
        self.values: list = []

    def add(self, t: float, value) -> None:
        self.t.append(t)
        self.values.append(value)

    def at(self, t: float):
        if not self.t:
            return None
        return self.values[max(0, bisect.bisect_right(self.t, t) - 1)]


class RunLogScene:
    title = "run log"

    def __init__(self, server, entries: list[dict]):
        from manipla.agents.messages import EffectorState, JointState, Wrench
        from manipla.agents.systemfile import normalise

        header = next((e for e in entries if e["kind"] == "system"), None)
        spec = normalise(header["spec"], "the logged system") if header else {}
        self.entries = entries
        self.duration = max([float(e["t"]) for e in entries if "t" in e] + [0.0])
        self.world: World | None = None
        self.joints: dict[str, _Series] = {}
        self.wrenches: dict[str, _Series] = {}
        if spec.get("world"):
            from manipla.sim import World

            self.world = World.from_spec(spec["world"])
            self.view = MujocoScene(server, self.world.scene.model, "/cell")
            self.joints = {name: _Series() for name in self.world.scene.arms}
        for t, topic, body in _messages(entries):
            arm = topic.removesuffix("/state")
            if isinstance(body, (JointState, EffectorState)) and arm in self.joints:
                self.joints[arm].add(t, np.asarray(body.q, float))
            if isinstance(body, Wrench):
                self.wrenches.setdefault(topic, _Series()).add(t, (body.force, body.torque))
            elif isinstance(body, EffectorState) and len(body.wrench) == 6:
                self.wrenches.setdefault(topic, _Series()).add(t, (body.wrench[:3], body.wrench[3:]))
        self.behaviour: dict[str, _Series] = {}
        self.state: dict[str, _Series] = {}
        self.notes = _Series()
        for e in entries:
            if e["kind"] == "switch":
                self.behaviour.setdefault(e["agent"], _Series()).add(float(e["t"]), e["after"])
            elif e["kind"] == "lifecycle":
                self.state.setdefault(e["agent"], _Series()).add(float(e["t"]), e["after"])
            elif e["kind"] == "note":
                self.notes.add(float(e["t"]), e.get("text", "").strip())
            elif e["kind"] == "fault":
                self.notes.add(float(e["t"]), f"fault in {e.get('agent', '?')}: {e.get('reason', '')}")
        self.steps = _steps(entries, spec)
        self.views = _views(spec)

    def pose(self, t: float) -> None:
        """Set the world's arms to their joints at t (a log without a world has none to set)."""
        if self.world is None:
            return
        scene = self.world.scene
        for name, series in self.joints.items():
            q = series.at(t)
            if q is not None:
                scene.data.qpos[scene.arm(name).qpos] = q
        import mujoco

        mujoco.mj_kinematics(scene.model, scene.data)

    def show(self, t: float) -> str:
        if self.world is not None:
            self.pose(t)
            self.view.update(self.world.scene.data)
        agents = sorted(set(self.behaviour) | set(self.state))
        lines = ["agents"] + [
            f"- {a}: {self.state[a].at(t) if a in self.state else '?'}, "
            f"{self.behaviour[a].at(t) if a in self.behaviour else '-'}"
            for a in agents
        ]
        for topic, series in sorted(self.wrenches.items()):
            value = series.at(t)
            if value is not None:
                force, torque = value
                lines.append(
                    f"\n{topic}: force {np.linalg.norm(force):.2f} N "
                    f"({', '.join(f'{v:.2f}' for v in force)}), torque {np.linalg.norm(torque):.3f} N·m"
                )
        for name, series in self.joints.items():
            q = series.at(t)
            if q is not None:
                lines.append(f"\n{name} joints: " + ", ".join(f"{np.degrees(v):.1f}" for v in q) + " °")
        note = self.notes.at(t) if self.notes.t and self.notes.t[0] <= t else None
        if note:
            lines.append(f"\nlast note: {note}")
        return "\n".join(lines)


def _steps(entries: list[dict], spec: dict) -> list[Step]:
    """The MP's behaviour switches (every agent's where the log has no MP), as timeline steps."""
    mps = {a["name"] for a in spec.get("agents", []) if a.get("role") == "MP"}
    switches = [e for e in entries if e["kind"] == "switch" and (not mps or e["agent"] in mps)]
    if not switches:
        end = max([float(e["t"]) for e in entries if "t" in e] + [0.0])
        return [Step("the run", 0.0, end, f"{len(entries)} log entries, no behaviour switch")]
    steps: list[Step] = []
    for i, e in enumerate(switches):
        end = (
            float(switches[i + 1]["t"]) if i + 1 < len(switches) else max(float(e["t"]), steps[-1].end if steps else 0)
        )
        steps.append(Step(f"{e['agent']}: {e['after']}", float(e["t"]), end, f"from {e['before'] or '(start)'}"))
    return steps


def _views(spec: dict) -> dict:
    world = spec.get("world") or {}
    camera = world.get("camera")
    bases = np.array([a.get("base_m", [0, 0, 0]) for a in world.get("arms", [])] or [[0.0, 0.0, 0.0]], float)
    centre = bases.mean(axis=0) + [0.0, 0.0, 0.6]
    views = {}
    if camera:
        views["the run's camera"] = (tuple(camera["eye_m"]), tuple(camera["target_m"]))
    views["arms"] = (tuple(centre + [0.6, -2.6, 1.2]), tuple(centre))
    views["from above"] = (tuple(centre + [0.0, -0.1, 3.0]), tuple(centre))
    return views
