"""Kernels that system files name: a supervising MP and a joint-moving ECP.

supervisor: the MP watches its peers (heartbeat deadline and, on Zenoh,
liveliness); when one is lost it enters "safe": it tells every ECP to hold
and records the task in progress as interrupted.
joint_mover: an ECP that ramps one EDP's joint targets towards a goal at a
bounded speed and finishes when the EDP reports it is there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .agent import Kernel
from .behaviour import Context
from .messages import Command, JointState, JointTarget, Report, Wrench


@dataclass
class Supervise:
    task: str
    name: str = "supervise"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["task"] = self.task

    def step(self, ctx: Context):
        return []

    def terminal(self, ctx: Context):
        return None


@dataclass
class Safe:
    name: str = "safe"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["sent_hold"] = False

    def step(self, ctx: Context):
        if ctx.memory["sent_hold"]:
            return []
        ctx.memory["sent_hold"] = True
        return [("ecp/command", Command("hold")),
                ("report/mp", Report(ctx.memory.get("task", "-"), "interrupted",
                                     f"peer lost: {ctx.memory.get('lost', '?')}"))]

    def terminal(self, ctx: Context):
        return None


def supervisor(watch: list[str], deadline: float = 0.1, task: str = "motion") -> Kernel:
    def lost(ctx: Context, peer: str) -> str:
        ctx.memory["lost"] = peer
        return "safe"

    return Kernel([Supervise(task), Safe()], subscriptions=["report/*"],
                  watch={p: deadline for p in watch}, on_peer_lost=lost)


@dataclass
class Ramp:
    edp: str
    goal: list[float]
    speed: float
    name: str = "ramp"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["target"] = None

    def step(self, ctx: Context):
        state = ctx.latest(f"{self.edp}/state")
        if state is None:
            return []
        if ctx.memory["target"] is None:
            ctx.memory["target"] = np.array(state.q, dtype=float)
        target = ctx.memory["target"]
        step = np.clip(np.asarray(self.goal) - target, -self.speed * ctx.period, self.speed * ctx.period)
        ctx.memory["target"] = target + step
        return [(f"{self.edp}/target", JointTarget(ctx.memory["target"].tolist()))]

    def terminal(self, ctx: Context):
        if isinstance(ctx.latest("ecp/command"), Command) and ctx.latest("ecp/command").name == "hold":
            return "hold"
        state = ctx.latest(f"{self.edp}/state")
        if state is not None and np.abs(np.asarray(state.q) - self.goal).max() < 1e-3:
            return "hold"
        return None


@dataclass
class HoldStill:
    name: str = "hold"

    def initialise(self, ctx: Context) -> None:
        pass

    def step(self, ctx: Context):
        return []

    def terminal(self, ctx: Context):
        return None


def joint_mover(edp: str, goal: list[float], speed: float = 0.5) -> Kernel:
    return Kernel([Ramp(edp, goal, speed), HoldStill()], subscriptions=[f"{edp}/state", "ecp/command"])


@dataclass
class Servo:
    """EDP behaviour: each period, take the newest order, advance the arm, report."""

    name_: str
    driver: object
    period: float
    name: str = "servo"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["order_seq"] = -1

    def step(self, ctx: Context):
        got = ctx.inputs.get(f"{self.name_}/target")
        if got is not None and got[0].seq != ctx.memory["order_seq"]:
            ctx.memory["order_seq"] = got[0].seq
            self.driver.move_joints(got[1].q)
        command = ctx.latest("ecp/command")
        if isinstance(command, Command) and command.name == "hold" and not ctx.memory.get("holding"):
            ctx.memory["holding"] = True
            self.driver.hold()
        self.driver.scene.step(self.period)
        state = self.driver.state()
        return [(f"{self.name_}/state", JointState(state.q.tolist(), state.qd.tolist())),
                (f"{self.name_}/wrench", Wrench(state.wrench[:3].tolist(), state.wrench[3:].tolist()))]

    def terminal(self, ctx: Context):
        return None


def mujoco_edp(name: str, robot: str = "irp6_5dof", q0: list[float] | None = None,
               period: float = 0.002) -> Kernel:
    """An EDP driving one simulated arm in MuJoCo (its own single-arm world)."""
    from ..sim import DualArmScene, EffectorDriver

    scene = DualArmScene.build(arms=[(robot, np.eye(4), name)])
    if q0 is not None:
        scene.set_joints(name, q0)
    driver = EffectorDriver(scene, name)
    return Kernel([Servo(name, driver, period)], subscriptions=[f"{name}/target", "ecp/command"])
