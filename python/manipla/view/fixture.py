"""A fixture plan in the viewer: the bench of docking pins, each agent's mobile base, tripod PKM and
head, the tool running along the tool line, over the plan's motion timeline.

Drawn from the plan file alone (`fixture.planfile.fixture_to_dict`), in
metres (the plan is in mm). Over time, per agent (`agent_at`):

- the base stands on its step's pins; between two steps with pivots it
  swings about each pivot's pin by ±60° in turn (eq. 31–33's base moves);
- the PKM (`fixture.pkm`'s simple model: it turns about the base centre,
  its platform level, the wrist tilted by τ) holds its support
  configuration from t^S_M to t^F_M and goes through the plan's transfer
  configurations in between (lower, retract before the base moves;
  rotate, under, raise after), legs from the same inverse kinematics;
- the head is lit (opaque) while it supports, t^S_H to t^F_H.

The tool point follows the tool timeline (`fixture.animate.tool_keys`).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np
import trimesh

from manipla.fixture.animate import tool_keys
from manipla.fixture.draw import AGENT_COLOURS, bench_pins

from .mjscene import merged
from .timeline import Step

MM = 1e-3
CONFIG_KEYS = ("phi", "rho", "tau", "z", "q6")


def _hex(colour: str) -> tuple[int, int, int]:
    return int(colour[1:3], 16), int(colour[3:5], 16), int(colour[5:7], 16)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class AgentState:
    centre: tuple[float, float]  # base centre (mm)
    heading: float  # base heading (rad)
    config: dict  # PKM configuration (phi, rho, tau, z, q6), relative to the base
    step: int  # index into the agent's steps of the step under way or next
    phase: str  # what the agent does now
    locked: bool  # its head supports the part


class FixtureMotion:
    """Where every agent and the tool are at any time of a fixture plan (mm, rad)."""

    def __init__(self, plan: dict):
        motion = plan.get("motion") or {}
        if not motion.get("agents") or not any(a["steps"] for a in motion["agents"]):
            raise ValueError("the plan has no motion of the agents to show; plan it with `manipla fixture plan`")
        self.plan, self.prm = plan, plan["parameters"]
        bench = self.prm["bench"]
        pins = bench_pins(bench)
        self.pin_xy = {(i % int(bench["columns"]), i // int(bench["columns"])): p for i, p in enumerate(pins)}
        self.agents = [sorted(a["steps"], key=lambda s: s["head"]) for a in motion["agents"]]
        self.agent_ids = [int(a["agent"]) for a in motion["agents"]]
        self._keys = [self._config_keys(steps) for steps in self.agents]
        tool = motion.get("tool")
        self.tool = (
            tool_keys([tuple(p) for p in plan["path"]["points"]], plan["path"]["kind"] == "contour", tool)
            if tool and tool.get("timeline")
            else []
        )
        ends = [s[part]["tF"] for steps in self.agents for s in steps for part in "hbp" if "tF" in s[part]]
        self.duration = max(ends + [float(tool["end"]) if tool else 0.0])

    def _config_keys(self, steps) -> list[tuple[float, dict]]:
        """(time, configuration) keyframes of one agent's PKM."""
        keys: list[tuple[float, dict]] = []
        for j, s in enumerate(steps):
            p = s["p"]
            transfer = p.get("transfer") or [p["config"]]
            if j == 0:
                t0 = min(s["b"]["tS"], p["tS"])
                keys += _spread(transfer, t0, p["tS"])
            else:
                prev = steps[j - 1]
                if s["b"]["pivots"]:
                    before = [c for c in transfer if c["name"] in ("lower", "retract")]
                    after = [c for c in transfer if c["name"] not in ("lower", "retract")]
                    keys += _spread(before, prev["p"]["tF"], prev["b"]["tF"])
                    if before:
                        keys.append((s["b"]["tS"], before[-1]))
                    keys += _spread(after, s["b"]["tS"], p["tS"])
                else:
                    keys += _spread(transfer, prev["p"]["tF"], p["tS"])
            keys.append((p["tF"], p["config"]))
        return keys

    def base_at(self, agent: int, t: float) -> tuple[tuple[float, float], float, str]:
        """(centre, heading, phase) of one agent's base at time t."""
        steps = self.agents[agent]
        for j, s in enumerate(steps):
            b = s["b"]
            if t < b["tS"] and j > 0 and b["pivots"] and t > steps[j - 1]["b"]["tF"]:
                return self._pivoting(steps[j - 1]["b"], b, t)
            if t <= b["tF"] or j == len(steps) - 1:
                if t < b["tS"] and j > 0:
                    b = steps[j - 1]["b"]
                return (b["x"], b["y"]), b["heading"], "base docked"
        raise AssertionError("unreachable")

    def _pivoting(self, a: dict, b: dict, t: float):
        """The base swinging through b's pivots (each ±60° about a leg's pin), evenly over the move."""
        pivots = b["pivots"]
        g = (t - a["tF"]) / max(b["tS"] - a["tF"], 1e-9) * len(pivots)
        centre, heading = np.array([a["x"], a["y"]], float), float(a["heading"])
        for i, pv in enumerate(pivots):
            share = min(max(g - i, 0.0), 1.0)
            if share == 0.0:
                break
            pin = np.array(self.pin_xy[tuple(pv["pin"])], float)
            angle = pv["sign"] * math.pi / 3 * share
            c, s_ = math.cos(angle), math.sin(angle)
            d = centre - pin
            centre = pin + np.array([c * d[0] - s_ * d[1], s_ * d[0] + c * d[1]])
            heading += angle
        return (
            (float(centre[0]), float(centre[1])),
            _wrap(heading),
            f"base moving: pivot {min(int(g) + 1, len(pivots))} of {len(pivots)}",
        )

    def config_at(self, agent: int, t: float) -> dict:
        keys = self._keys[agent]
        times = [k[0] for k in keys]
        i = bisect.bisect_right(times, t)
        if i == 0:
            return dict(keys[0][1])
        if i == len(keys):
            return dict(keys[-1][1])
        (ta, a), (tb, b) = keys[i - 1], keys[i]
        f = (t - ta) / (tb - ta) if tb > ta else 1.0
        out = {k: a[k] + f * (b[k] - a[k]) for k in CONFIG_KEYS}
        out["phi"] = a["phi"] + f * _wrap(b["phi"] - a["phi"])
        out["name"] = b.get("name", "")
        return out

    def agent_at(self, agent: int, t: float) -> AgentState:
        centre, heading, phase = self.base_at(agent, t)
        steps = self.agents[agent]
        j = next((j for j, s in enumerate(steps) if t <= s["p"]["tF"]), len(steps) - 1)
        h = steps[j]["h"]
        locked = h["tS"] <= t <= h["tF"]
        config = self.config_at(agent, t)
        if locked:
            phase = f"supports head {steps[j]['head'] + 1}"
        elif phase == "base docked" and steps[j]["p"]["tS"] > t:
            phase = f"PKM to head {steps[j]['head'] + 1}: {config.get('name', '')}"
        elif phase == "base docked":
            phase = f"PKM leaves head {steps[j]['head'] + 1}"
        return AgentState(centre, heading, config, j, phase, locked)

    def head_pose(self, state: AgentState) -> tuple[np.ndarray, float]:
        """(centroid xyz, rotation about z) of the agent's head (mm, rad); the head stays level."""
        c, direction = state.config, state.heading + state.config["phi"]
        x = state.centre[0] + c["rho"] * math.cos(direction)
        y = state.centre[1] + c["rho"] * math.sin(direction)
        return np.array([x, y, c["z"]]), direction + c["q6"]

    def legs(self, state: AgentState) -> np.ndarray:
        """(5, 2, 3) segments: the three tripod legs, platform → wrist, wrist → head (mm)."""
        k, c = self.prm["pkm"], state.config
        direction = state.heading + c["phi"]
        R = np.array(
            [[math.cos(direction), -math.sin(direction), 0], [math.sin(direction), math.cos(direction), 0], [0, 0, 1]]
        )
        origin = np.array([*state.centre, 0.0])
        px = c["rho"] - k["mount"] - k["tool_offset"] * math.sin(c["tau"])
        pz = c["z"] - k["tool_offset"] * math.cos(c["tau"]) - k["wrist_offset"]
        lower = [np.array([k["mount"] + l[0], l[1], 0.0]) for l in k["lower_joints"]]
        upper = [np.array([k["mount"] + px + u[0], u[1], pz]) for u in k["upper_joints"]]
        platform = np.array([k["mount"] + px, 0.0, pz])
        wrist = platform + [0.0, 0.0, k["wrist_offset"]]
        head = np.array([c["rho"], 0.0, c["z"]])
        local = [(a, b) for a, b in zip(lower, upper)] + [(platform, wrist), (wrist, head)]
        return np.array([[origin + R @ a, origin + R @ b] for a, b in local])

    def tool_at(self, t: float) -> tuple[float, float] | None:
        if not self.tool:
            return None
        times = [k[0] for k in self.tool]
        i = bisect.bisect_right(times, t)
        if i == 0:
            return self.tool[0][1:]
        if i == len(self.tool):
            return self.tool[-1][1:]
        (ta, xa, ya), (tb, xb, yb) = self.tool[i - 1], self.tool[i]
        f = (t - ta) / (tb - ta) if tb > ta else 1.0
        return xa + f * (xb - xa), ya + f * (yb - ya)


def _spread(configs: list[dict], t0: float, t1: float) -> list[tuple[float, dict]]:
    """Configurations reached evenly over [t0, t1], the last at t1."""
    n = len(configs)
    return [(t0 + (i + 1) / n * (t1 - t0), c) for i, c in enumerate(configs)]


def _prism(side: float, height: float) -> trimesh.Trimesh:
    """An equilateral triangle of side `side` (a vertex along +x), `height` thick, centred at the origin."""
    r = side / math.sqrt(3)
    triangle = [(r * math.cos(k * 2 * math.pi / 3), r * math.sin(k * 2 * math.pi / 3)) for k in range(3)]
    vertices = [(x, y, z) for z in (-height / 2, height / 2) for x, y in triangle]
    faces = [(0, 2, 1), (3, 4, 5)] + [
        f for k in range(3) for f in ((k, (k + 1) % 3, 3 + (k + 1) % 3), (k, 3 + (k + 1) % 3, 3 + k))
    ]
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    mesh.unmerge_vertices()
    return mesh


def _quat_z(angle: float) -> tuple[float, float, float, float]:
    return (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))


class FixtureScene:
    title = "fixture plan"

    def __init__(self, server, plan: dict):
        self.motion = m = FixtureMotion(plan)
        self.server, prm = server, m.prm
        scene = server.scene
        pins = np.array(list(m.pin_xy.values()))
        lo, hi = pins.min(axis=0) - prm["base"]["radius"], pins.max(axis=0) + prm["base"]["radius"]
        centre, size = (lo + hi) / 2 * MM, (hi - lo) * MM
        scene.add_box(
            "/bench", color=(205, 205, 210), dimensions=(size[0], size[1], 0.02), position=(centre[0], centre[1], -0.01)
        )
        studs = merged(
            [
                trimesh.creation.cylinder(
                    radius=0.02, height=0.012, sections=12, transform=_translate(x * MM, y * MM, 0.006)
                )
                for x, y in pins
            ]
        )
        scene.add_mesh_simple(
            "/pins", np.asarray(studs.vertices, np.float32), np.asarray(studs.faces, np.uint32), color=(120, 120, 125)
        )
        side, thick = float(prm["head"]["side"]), float(prm["head"]["height"])
        top = (float(prm["pkm"]["support_height"]) + thick / 2) * MM
        points = np.array(plan["path"]["points"], float) * MM
        ring = np.vstack([points, points[:1]]) if plan["path"]["kind"] == "contour" else points
        line = np.stack([ring[:-1], ring[1:]], axis=1)
        scene.add_line_segments(
            "/part/tool_line",
            np.concatenate([line, np.full((len(line), 2, 1), top)], axis=2),
            colors=(20, 20, 20),
            thickness=4.0,
            thickness_units="screen",
        )
        outlines = []
        for h in plan["heads"]:
            r = side / math.sqrt(3)
            corners = [
                (
                    h["x"] + r * math.cos(h["theta"] + k * 2 * math.pi / 3),
                    h["y"] + r * math.sin(h["theta"] + k * 2 * math.pi / 3),
                )
                for k in range(3)
            ]
            outlines += [(corners[k], corners[(k + 1) % 3]) for k in range(3)]
        outline = np.array(outlines) * MM
        scene.add_line_segments(
            "/part/supports",
            np.concatenate([outline, np.full((len(outline), 2, 1), top)], axis=2),
            colors=(150, 150, 150),
            thickness=1.5,
            thickness_units="screen",
        )
        self.tool = scene.add_cylinder("/tool", radius=0.01, height=0.12, color=(200, 30, 30))
        prism = _prism(side * MM, thick * MM)
        circum = float(prm["base"]["leg_side"]) / math.sqrt(3) * MM
        self.bases, self.heads, self.pkms = [], [], []
        for i, a in enumerate(m.agent_ids):
            colour = _hex(AGENT_COLOURS[a % len(AGENT_COLOURS)])
            base = scene.add_frame(f"/agent{a + 1}/base", show_axes=False)
            scene.add_cylinder(
                f"/agent{a + 1}/base/plate",
                radius=float(prm["base"]["radius"]) * MM,
                height=0.03,
                color=colour,
                opacity=0.45,
                position=(0.0, 0.0, 0.05),
            )
            for k in range(3):
                angle = k * 2 * math.pi / 3
                scene.add_cylinder(
                    f"/agent{a + 1}/base/leg{k}",
                    radius=0.025,
                    height=0.05,
                    color=colour,
                    position=(circum * math.cos(angle), circum * math.sin(angle), 0.025),
                )
            self.bases.append(base)
            self.pkms.append(
                scene.add_line_segments(
                    f"/agent{a + 1}/pkm",
                    np.zeros((5, 2, 3), np.float32),
                    colors=colour,
                    thickness=0.018,
                    thickness_units="world",
                )
            )
            self.heads.append(
                scene.add_mesh_simple(
                    f"/agent{a + 1}/head",
                    np.asarray(prism.vertices, np.float32),
                    np.asarray(prism.faces, np.uint32),
                    color=colour,
                    flat_shading=True,
                )
            )
        self.steps = _steps(m)
        self.duration = m.duration
        x, y = centre
        self.views = {
            "bench": ((x + 0.6, y - 3.2, 3.0), (x, y, 0.3)),
            "from above": ((x, y - 0.3, 5.0), (x, y, 0.0)),
            "close to the part": ((x + 0.3, y - 1.4, 1.5), (x, y, 0.5)),
        }

    def show(self, t: float) -> str:
        m, lines = self.motion, []
        with self.server.atomic():
            for i, a in enumerate(m.agent_ids):
                state = m.agent_at(i, t)
                self.bases[i].position = (state.centre[0] * MM, state.centre[1] * MM, 0.0)
                self.bases[i].wxyz = _quat_z(state.heading)
                self.pkms[i].points = (m.legs(state) * MM).astype(np.float32)
                xyz, rotation = m.head_pose(state)
                self.heads[i].position, self.heads[i].wxyz = tuple(xyz * MM), _quat_z(rotation)
                self.heads[i].opacity = 1.0 if state.locked else 0.55
                c = state.config
                lines.append(
                    f"- agent {a + 1}: {state.phase}; base at ({state.centre[0]:.0f}, "
                    f"{state.centre[1]:.0f}) mm, {math.degrees(state.heading):.0f}°; PKM φ "
                    f"{math.degrees(c['phi']):.0f}°, ρ {c['rho']:.0f} mm, τ {math.degrees(c['tau']):.0f}°, "
                    f"z {c['z']:.0f} mm"
                )
            tool = m.tool_at(t)
            if tool is not None:
                top = (m.prm["pkm"]["support_height"] + m.prm["head"]["height"] / 2) * MM
                self.tool.position = (tool[0] * MM, tool[1] * MM, top + 0.06)
                lines.insert(0, f"tool at ({tool[0]:.0f}, {tool[1]:.0f}) mm")
        return "\n".join(lines)


def _translate(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _steps(m: FixtureMotion) -> list[Step]:
    """One timeline entry per supported head, in the order the heads lock."""
    out = []
    for i, steps in enumerate(m.agents):
        agent = m.agent_ids[i] + 1
        for s in steps:
            h, b, p = s["h"], s["b"], s["p"]
            x, y, theta = h["pose"]
            c = p["config"]
            details = "\n".join(
                [
                    f"- head at ({x:.0f}, {y:.0f}) mm, {math.degrees(theta):.0f}°; locked {h['tS']:.1f}–{h['tF']:.1f} s",
                    f"- base on pins {', '.join(f'({q[0]},{q[1]})' for q in b['legs'])}, {len(b['pivots'])} pivot(s) "
                    f"to get there; docked {b['tS']:.1f}–{b['tF']:.1f} s",
                    f"- PKM φ {math.degrees(c['phi']):.1f}°, ρ {c['rho']:.0f} mm, τ {math.degrees(c['tau']):.1f}°, "
                    f"z {c['z']:.0f} mm, q6 {math.degrees(c['q6']):.1f}°, legs "
                    + ", ".join(f"{v:.0f}" for v in c["legs"])
                    + f" mm; {p['tS']:.1f}–{p['tF']:.1f} s",
                ]
            )
            out.append(Step(f"head {s['head'] + 1}: agent {agent}", h["tS"], h["tF"], details))
    return sorted(out, key=lambda s: s.start)
