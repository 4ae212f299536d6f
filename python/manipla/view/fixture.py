"""A fixture plan in the viewer: the bench of docking pins, each agent's mobile base, tripod PKM and
head, the tool running along the tool line, over the plan's motion timeline.

Drawn from the plan file alone (`fixture.planfile_read.PlanFile`), in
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
from manipla.fixture.planfile_read import BaseStep, Interval, PkmConfig, PlanFile
from manipla.fixture.planfile_read import Step as PlanStep

from .mjscene import merged
from .timeline import Step

MM = 1e-3


def _hex(colour: str) -> tuple[int, int, int]:
    return int(colour[1:3], 16), int(colour[3:5], 16), int(colour[5:7], 16)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class AgentState:
    centre: tuple[float, float]  # base centre (mm)
    heading: float  # base heading (rad)
    config: PkmConfig  # relative to the base; between two planned ones interpolated (legs: those of the later)
    step: int  # index into the agent's steps of the step under way or next
    phase: str  # what the agent does now
    locked: bool  # its head supports the part


class FixtureMotion:
    """Where every agent and the tool are at any time of a fixture plan (mm, rad)."""

    def __init__(self, plan: PlanFile):
        motion = plan.motion
        if motion is None or not any(a.steps for a in motion.agents):
            raise ValueError("the plan has no motion of the agents to show; plan it with `manipla fixture plan`")
        self.plan, self.prm = plan, plan.parameters
        bench = self.prm.bench
        self.pin_xy = {(i % bench.columns, i // bench.columns): p for i, p in enumerate(bench_pins(bench))}
        self.agents = [[_timed(s) for s in sorted(a.steps, key=lambda s: s.head)] for a in motion.agents]
        self.agent_ids = [a.agent for a in motion.agents]
        self._keys = [self._config_keys(steps) for steps in self.agents]
        tool = motion.tool
        self.tool = tool_keys(list(plan.path.points), plan.path.closed, tool) if tool and tool.timeline else []
        ends = [i.end_s for steps in self.agents for s in steps for i in (s.head_times, s.docked, s.pkm_times)]
        self.duration = max(ends + [tool.end if tool else 0.0])

    def _config_keys(self, steps: list[_TimedStep]) -> list[tuple[float, PkmConfig]]:
        """(time, configuration) keyframes of one agent's PKM."""
        keys: list[tuple[float, PkmConfig]] = []
        for j, s in enumerate(steps):
            p, docked = s.pkm_times, s.docked
            transfer = list(s.transfer) or [s.support]
            if j == 0:
                t0 = min(docked.start_s, p.start_s)
                keys += _spread(transfer, t0, p.start_s)
            else:
                prev = steps[j - 1]
                if s.base.pivots:
                    before = [c for c in transfer if c.name in ("lower", "retract")]
                    after = [c for c in transfer if c.name not in ("lower", "retract")]
                    keys += _spread(before, prev.pkm_times.end_s, prev.docked.end_s)
                    if before:
                        keys.append((docked.start_s, before[-1]))
                    keys += _spread(after, docked.start_s, p.start_s)
                else:
                    keys += _spread(transfer, prev.pkm_times.end_s, p.start_s)
            keys.append((p.end_s, s.support))
        return keys

    def base_at(self, agent: int, t: float) -> tuple[tuple[float, float], float, str]:
        """(centre, heading, phase) of one agent's base at time t."""
        steps = self.agents[agent]
        for j, s in enumerate(steps):
            if t < s.docked.start_s and j > 0 and s.base.pivots and t > steps[j - 1].docked.end_s:
                return self._pivoting(steps[j - 1], s, t)
            if t <= s.docked.end_s or j == len(steps) - 1:
                b = steps[j - 1].base if t < s.docked.start_s and j > 0 else s.base
                return (b.x, b.y), b.heading, "base docked"
        raise AssertionError("unreachable")

    def _pivoting(self, a: _TimedStep, b: _TimedStep, t: float):
        """The base swinging through b's pivots (each ±60° about a leg's pin), evenly over the move."""
        pivots = b.base.pivots
        g = (t - a.docked.end_s) / max(b.docked.start_s - a.docked.end_s, 1e-9) * len(pivots)
        centre, heading = np.array([a.base.x, a.base.y], float), a.base.heading
        for i, pv in enumerate(pivots):
            share = min(max(g - i, 0.0), 1.0)
            if share == 0.0:
                break
            pin = np.array(self.pin_xy[pv.pin], float)
            angle = pv.sign * math.pi / 3 * share
            c, s_ = math.cos(angle), math.sin(angle)
            d = centre - pin
            centre = pin + np.array([c * d[0] - s_ * d[1], s_ * d[0] + c * d[1]])
            heading += angle
        return (
            (float(centre[0]), float(centre[1])),
            _wrap(heading),
            f"base moving: pivot {min(int(g) + 1, len(pivots))} of {len(pivots)}",
        )

    def config_at(self, agent: int, t: float) -> PkmConfig:
        keys = self._keys[agent]
        times = [k[0] for k in keys]
        i = bisect.bisect_right(times, t)
        if i == 0:
            return keys[0][1]
        if i == len(keys):
            return keys[-1][1]
        (ta, a), (tb, b) = keys[i - 1], keys[i]
        f = (t - ta) / (tb - ta) if tb > ta else 1.0
        return PkmConfig(
            b.name,
            a.phi + f * _wrap(b.phi - a.phi),
            a.rho + f * (b.rho - a.rho),
            a.tau + f * (b.tau - a.tau),
            a.z + f * (b.z - a.z),
            a.q6 + f * (b.q6 - a.q6),
            b.legs,
        )

    def agent_at(self, agent: int, t: float) -> AgentState:
        centre, heading, phase = self.base_at(agent, t)
        steps = self.agents[agent]
        j = next((j for j, s in enumerate(steps) if t <= s.pkm_times.end_s), len(steps) - 1)
        h = steps[j].head_times
        locked = h.start_s <= t <= h.end_s
        config = self.config_at(agent, t)
        if locked:
            phase = f"supports head {steps[j].head + 1}"
        elif phase == "base docked" and steps[j].pkm_times.start_s > t:
            phase = f"PKM to head {steps[j].head + 1}: {config.name}"
        elif phase == "base docked":
            phase = f"PKM leaves head {steps[j].head + 1}"
        return AgentState(centre, heading, config, j, phase, locked)

    def head_pose(self, state: AgentState) -> tuple[np.ndarray, float]:
        """(centroid xyz, rotation about z) of the agent's head (mm, rad); the head stays level."""
        c, direction = state.config, state.heading + state.config.phi
        x = state.centre[0] + c.rho * math.cos(direction)
        y = state.centre[1] + c.rho * math.sin(direction)
        return np.array([x, y, c.z]), direction + c.q6

    def legs(self, state: AgentState) -> np.ndarray:
        """(5, 2, 3) segments: the three tripod legs, platform → wrist, wrist → head (mm)."""
        k, c = self.prm.pkm, state.config
        direction = state.heading + c.phi
        R = np.array(
            [[math.cos(direction), -math.sin(direction), 0], [math.sin(direction), math.cos(direction), 0], [0, 0, 1]]
        )
        origin = np.array([*state.centre, 0.0])
        px = c.rho - k.mount - k.tool_offset * math.sin(c.tau)
        pz = c.z - k.tool_offset * math.cos(c.tau) - k.wrist_offset
        lower = [np.array([k.mount + l[0], l[1], 0.0]) for l in k.lower_joints]
        upper = [np.array([k.mount + px + u[0], u[1], pz]) for u in k.upper_joints]
        platform = np.array([k.mount + px, 0.0, pz])
        wrist = platform + [0.0, 0.0, k.wrist_offset]
        head = np.array([c.rho, 0.0, c.z])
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


@dataclass(frozen=True)
class _TimedStep:
    """A plan step with the times the viewer needs (a motion without a tool timeline has none)."""

    head: int
    pose: tuple[float, float, float]
    head_times: Interval
    base: BaseStep
    docked: Interval
    support: PkmConfig
    transfer: tuple[PkmConfig, ...]
    pkm_times: Interval


def _timed(s: PlanStep) -> _TimedStep:
    if s.pkm is None or s.pkm.holds is None or s.locked is None or s.base.docked is None:
        raise ValueError(f"step {s.head} of the plan has no PKM times to show; plan it with `manipla fixture plan`")
    return _TimedStep(s.head, s.pose, s.locked, s.base, s.base.docked, s.pkm.support, s.pkm.transfer, s.pkm.holds)


def _spread(configs: list[PkmConfig], t0: float, t1: float) -> list[tuple[float, PkmConfig]]:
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

    def __init__(self, server, plan: PlanFile):
        self.motion = m = FixtureMotion(plan)
        self.server, prm = server, m.prm
        scene = server.scene
        pins = np.array(list(m.pin_xy.values()))
        lo, hi = pins.min(axis=0) - prm.base.radius, pins.max(axis=0) + prm.base.radius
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
        side, thick = prm.head.side, prm.head.height
        top = (prm.pkm.support_height + thick / 2) * MM
        points = np.array(plan.path.points, float) * MM
        ring = np.vstack([points, points[:1]]) if plan.path.closed else points
        line = np.stack([ring[:-1], ring[1:]], axis=1)
        scene.add_line_segments(
            "/part/tool_line",
            np.concatenate([line, np.full((len(line), 2, 1), top)], axis=2),
            colors=(20, 20, 20),
            thickness=4.0,
            thickness_units="screen",
        )
        outlines = []
        for h in plan.heads:
            r = side / math.sqrt(3)
            corners = [
                (
                    h.x + r * math.cos(h.theta + k * 2 * math.pi / 3),
                    h.y + r * math.sin(h.theta + k * 2 * math.pi / 3),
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
        circum = prm.base.leg_side / math.sqrt(3) * MM
        self.bases, self.heads, self.pkms = [], [], []
        for i, a in enumerate(m.agent_ids):
            colour = _hex(AGENT_COLOURS[a % len(AGENT_COLOURS)])
            base = scene.add_frame(f"/agent{a + 1}/base", show_axes=False)
            scene.add_cylinder(
                f"/agent{a + 1}/base/plate",
                radius=prm.base.radius * MM,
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
                    f"{math.degrees(c.phi):.0f}°, ρ {c.rho:.0f} mm, τ {math.degrees(c.tau):.0f}°, "
                    f"z {c.z:.0f} mm"
                )
            tool = m.tool_at(t)
            if tool is not None:
                top = (m.prm.pkm.support_height + m.prm.head.height / 2) * MM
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
            h, b, docked, p, c = s.head_times, s.base, s.docked, s.pkm_times, s.support
            x, y, theta = s.pose
            details = "\n".join(
                [
                    f"- head at ({x:.0f}, {y:.0f}) mm, {math.degrees(theta):.0f}°; locked {h.start_s:.1f}–{h.end_s:.1f} s",
                    f"- base on pins {', '.join(f'({q[0]},{q[1]})' for q in b.legs)}, {len(b.pivots)} pivot(s) "
                    f"to get there; docked {docked.start_s:.1f}–{docked.end_s:.1f} s",
                    f"- PKM φ {math.degrees(c.phi):.1f}°, ρ {c.rho:.0f} mm, τ {math.degrees(c.tau):.1f}°, "
                    f"z {c.z:.0f} mm, q6 {math.degrees(c.q6):.1f}°, legs "
                    + ", ".join(f"{v:.0f}" for v in c.legs)
                    + f" mm; {p.start_s:.1f}–{p.end_s:.1f} s",
                ]
            )
            out.append(Step(f"head {s.head + 1}: agent {agent}", h.start_s, h.end_s, details))
    return sorted(out, key=lambda s: s.start)
