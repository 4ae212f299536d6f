"""Kernels that system files name: MPs, ECPs and the MuJoCo EDP.

supervisor: the MP watches its peers (heartbeat deadline and, on Zenoh,
liveliness); when one is lost it enters "safe": it tells every ECP to hold
and records the task in progress as interrupted.
joint_mover: an ECP that ramps one EDP's joint targets towards a goal at a
bounded speed and finishes when the EDP reports it is there.
mujoco_edp: drives one simulated arm, in the system's shared world or in a
one-arm world of its own.
reach_and_push / coordinator: the dual-arm demo (see its system file).
The VSPs are in vsp.py, the UI in ui.py.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np

from .agent import Kernel, Watching
from .behaviour import Behaviour, Context, Quiet, carried
from .messages import Command, ForceTask, JointState, JointTarget, Report, Wrench
from .registry import kernel_factory
from .systemfile import block_fields

if TYPE_CHECKING:  # the simulation (MuJoCo) is imported only where an EDP is made
    from ..sim import EffectorDriver, TaskFrameCommand


@dataclass
class Supervise(Quiet):
    task: str
    name: str = "supervise"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["task"] = self.task


@dataclass
class Safe:
    """MP behaviour: tell every ECP to hold, once, and report the task interrupted (and why)."""

    me: str = "mp"
    name: str = "safe"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["sent_hold"] = False

    def step(self, ctx: Context):
        if ctx.memory["sent_hold"]:
            return []
        ctx.memory["sent_hold"] = True
        return [
            ("ecp/command", Command("hold")),
            (f"report/{self.me}", Report(ctx.memory.get("task", "-"), "interrupted", ctx.memory.get("why", "?"))),
        ]

    def terminal(self, ctx: Context):
        return None


@kernel_factory
def supervisor(watch: list[str], deadline: float = 0.1, task: str = "motion") -> Kernel:
    def lost(ctx: Context, peer: str) -> str:
        ctx.memory["why"] = f"peer lost: {peer}"
        return "safe"

    return Kernel(
        [Supervise(task), Safe()],
        subscriptions={"report/*": Report},
        watch={p: deadline for p in watch},
        on_peer_lost=lost,
    )


@dataclass
class Ramp:
    edp: str
    goal: list[float]
    speed: float
    name: str = "ramp"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["target"] = None

    def step(self, ctx: Context):
        state = ctx.latest_of(f"{self.edp}/state", JointState)
        if state is None:
            return []
        if ctx.memory["target"] is None:
            ctx.memory["target"] = np.array(state.q, dtype=float)
        target = ctx.memory["target"]
        step = np.clip(np.asarray(self.goal) - target, -self.speed * ctx.period, self.speed * ctx.period)
        ctx.memory["target"] = target + step
        return [(f"{self.edp}/target", JointTarget(ctx.memory["target"].tolist()))]

    def terminal(self, ctx: Context):
        ctx.memory["held_by_mp"] = False
        if _hold_ordered(ctx):
            ctx.memory["held_by_mp"] = True
            return "hold"
        state = ctx.latest_of(f"{self.edp}/state", JointState)
        if state is not None and np.abs(np.asarray(state.q) - self.goal).max() < 1e-3:
            return "hold"
        return None


@dataclass
class HoldStill(Quiet):
    name: str = "hold"


@dataclass
class Orphaned(Quiet):
    """ECP behaviour once its MP is lost: one order to hold at the measured joints, a note, then
    nothing (no motion resumes without a new system)."""

    edp: str
    name: str = "orphaned"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["orphan_sent"] = False

    def step(self, ctx: Context):
        state = ctx.latest_of(f"{self.edp}/state", JointState)
        if ctx.memory["orphan_sent"] or state is None:
            return []
        ctx.memory["orphan_sent"] = True
        ctx.note(f"{ctx.memory['why']}; holding where the arm stands")
        return [(f"{self.edp}/target", JointTarget(list(state.q)))]


def _watching(peer: str | None, deadline: float, safe: str, who: str) -> Watching:
    """A kernel's watch and reaction for one supervising or supervised peer (none: nothing)."""
    if peer is None:
        return {}

    def lost(ctx: Context, name: str) -> str:
        ctx.memory["why"] = f"{who}: lost {name}"
        return safe

    return {"watch": {peer: deadline}, "on_peer_lost": lost}


@kernel_factory
def joint_mover(
    edp: str, goal: list[float], speed: float = 0.5, mp: str | None = None, deadline: float = 0.2
) -> Kernel:
    """ECP: ramp to goal and hold; with `mp`, it watches the MP (heartbeat `deadline`, s) and holds
    by itself when the MP is lost."""
    return Kernel(
        [Ramp(edp, goal, speed), HoldStill(), Orphaned(edp)],
        subscriptions={f"{edp}/state": JointState, "ecp/command": Command},
        **_watching(mp, deadline, "orphaned", f"ECP of {edp}"),
    )


@dataclass
class Servo:
    """EDP behaviour: each period, take the newest order, report the joints.

    In a world of its own the EDP advances the physics itself (after the
    order, before the report); a shared world is advanced by the loop, once
    per cycle for all its arms. The wrist wrench is not reported here: force
    feedback is the force VSP's (vsp.py)."""

    name_: str
    driver: EffectorDriver
    period: float
    steps_world: bool = False
    name: str = "servo"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["order_seq"] = -1

    def step(self, ctx: Context):
        if not _hold_ordered(ctx):  # a hold outranks any order that came with it or after it
            self._take_orders(ctx)
        if self.steps_world:
            self.driver.scene.step(self.period)
        q, qd = self.driver.joints()
        return [(f"{self.name_}/state", JointState(q.tolist(), qd.tolist()))]

    def _take_orders(self, ctx: Context) -> None:
        got = ctx.inputs.get(f"{self.name_}/target")
        if got is not None and got[0].seq != ctx.memory["order_seq"]:
            ctx.memory["order_seq"] = got[0].seq
            target = carried(got[1], JointTarget)
            self._obey(ctx, got[0].sender, lambda: self.driver.move_joints(target.q))
        task = ctx.inputs.get(f"{self.name_}/force_task")
        if task is not None and task[0].seq != ctx.memory.get("task_seq"):
            ctx.memory["task_seq"] = task[0].seq
            push = carried(task[1], ForceTask)
            self._obey(ctx, task[0].sender, lambda: self.driver.task(_push_order(self.driver.state().tool_pose, push)))

    def _obey(self, ctx: Context, sender: str, order: Callable[[], None]) -> None:
        """Carry out an order, or refuse it: a non-finite, wrong-shape or out-of-range order is
        logged (at most once a second, with how many since) and the arm keeps its last good order
        — bad data must not take the EDP out of service."""
        try:
            order()
        except ValueError as exc:
            refused = ctx.memory["refused"] = ctx.memory.get("refused", 0) + 1
            if ctx.now - ctx.memory.get("refusal_noted", -float("inf")) >= 1.0:
                ctx.memory["refusal_noted"] = ctx.now
                ctx.note(f"{self.name_}: order from {sender} refused ({refused} so far): {exc}")

    def terminal(self, ctx: Context):
        if _hold_ordered(ctx):
            ctx.memory["why"] = f"{self.name_}: hold ordered by {ctx.inputs['ecp/command'][0].sender}"
            return "stopped"
        return None


def _hold_ordered(ctx: Context) -> bool:
    command = ctx.latest("ecp/command")
    return isinstance(command, Command) and command.name == "hold"


@dataclass
class Stopped:
    """EDP behaviour once its ECP is lost or the MP has ordered a hold (its safe state): hold at
    the measured joints, ignore orders, keep publishing the joints (a world of its own still
    steps). An order that was on its way when the hold came — an ECP's ramp runs on until the
    hold reaches it too — must not move the arm on: no motion resumes without a new system."""

    servo: Servo
    name: str = "stopped"

    def initialise(self, ctx: Context) -> None:
        self.servo.driver.hold()
        ctx.note(f"{ctx.memory['why']}; holding where the arm stands")

    def step(self, ctx: Context):
        if self.servo.steps_world:
            self.servo.driver.scene.step(self.servo.period)
        q, qd = self.servo.driver.joints()
        return [(f"{self.servo.name_}/state", JointState(q.tolist(), qd.tolist()))]

    def terminal(self, ctx: Context):
        return None


def _push_order(pose: np.ndarray, task: ForceTask) -> TaskFrameCommand:
    """Task-frame order: force on one axis of the current tool frame, the rest held."""
    from ..sim import FORCE, POSITION, TaskFrameCommand

    if task.axis not in range(6):
        raise ValueError(f"force task axis must be 0..5, got {task.axis}")
    selection = tuple(FORCE if i == task.axis else POSITION for i in range(6))
    wrench = np.zeros(6)
    wrench[task.axis] = task.force
    return TaskFrameCommand(frame=pose, selection=selection, target_pose=pose, target_wrench=wrench)


@kernel_factory
def mujoco_edp(
    name: str,
    robot: str = "irp6_5dof",
    q0: list[float] | None = None,
    period: float = 0.002,
    block: dict | None = None,
    world=None,
    ecp: str | None = None,
    deadline: float = 0.2,
) -> Kernel:
    """An EDP driving the simulated arm named after it.

    With the system's world (the launcher passes it when the system file has
    a `world` section) the arm is that world's, set up there; without one
    the EDP builds a one-arm world of its own from robot, q0 and block (an
    optional fixed box {centre: [x, y, z], half_extents: [a, b, c]}). With
    `ecp` it watches that ECP (heartbeat `deadline`, s) and, when it is lost,
    holds where the arm stands and takes no more orders.
    """
    own = world is None
    if own:
        from ..sim import World

        blocks = [] if block is None else [{"name": "block", **block_fields(block)}]
        world = World.from_spec(
            {"arms": [{"name": name, "robot": robot, **({} if q0 is None else {"q0_rad": q0})}], "blocks": blocks}
        )
    servo = Servo(name, world.driver(name), period, steps_world=own)
    return Kernel(
        [servo, Stopped(servo)],
        subscriptions={f"{name}/target": JointTarget, f"{name}/force_task": ForceTask, "ecp/command": Command},
        **_watching(ecp, deadline, "stopped", name),
    )


@dataclass
class Await(Quiet):
    """Wait for a named Command from the MP on this ECP's command topic."""

    topic: str
    command: str
    following: str
    name: str

    def terminal(self, ctx: Context):
        got = ctx.latest(self.topic)
        return self.following if isinstance(got, Command) and got.name == self.command else None


@dataclass
class AwaitReady(Await):
    """Wait for the command, and for a first heartbeat of every peer: a task started before
    the arms' processes are up would have the MP count them lost at once."""

    peers: tuple[str, ...] = ()

    def terminal(self, ctx: Context):
        ready = all(ctx.age(f"heartbeat/{p}") < float("inf") for p in self.peers)
        return super().terminal(ctx) if ready else None


@dataclass
class Reach(Ramp):
    """Ramp to the goal, then report to the MP: done on arrival, interrupted (with how far from the
    goal) when the MP's hold stopped it on the way."""

    me: str = ""
    name: str = "reach"

    def terminal(self, ctx: Context):
        following = super().terminal(ctx)
        if following is None:
            return None
        if ctx.memory["held_by_mp"]:  # stopped on the way: never "done"
            state = ctx.latest_of(f"{self.edp}/state", JointState)
            away = "" if state is None else f" {np.abs(np.asarray(state.q) - self.goal).max():.3f} rad from the goal"
            ctx.memory["report"] = Report("reach", "interrupted", f"stopped by the MP's hold{away}")
        else:
            ctx.memory["report"] = Report("reach", "done")
        return "report_reach"


@dataclass
class Tell(Quiet):
    """Send the report prepared by the previous behaviour, then go on."""

    me: str
    following: str
    name: str

    def step(self, ctx: Context):
        return [(f"report/{self.me}", ctx.memory["report"])]

    def terminal(self, ctx: Context):
        return self.following


@dataclass
class Push:
    """Order the push, then watch the wrist force (the force VSP's topic) until it has held."""

    edp: str
    force_topic: str
    axis: int
    force: float
    tolerance: float = 1.0
    hold_time: float = 0.3
    name: str = "push"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["sent"], ctx.memory["within_since"] = False, None

    def step(self, ctx: Context):
        if ctx.memory["sent"]:
            return []
        ctx.memory["sent"] = True
        return [(f"{self.edp}/force_task", ForceTask(self.axis, self.force))]

    def terminal(self, ctx: Context):
        wrench = ctx.latest_of(self.force_topic, Wrench)
        value = None if wrench is None else [*wrench.force, *wrench.torque][self.axis]
        if value is None or abs(value - self.force) > self.tolerance:
            ctx.memory["within_since"] = None
            return None
        ctx.memory["within_since"] = ctx.memory["within_since"] or ctx.now
        if ctx.now - ctx.memory["within_since"] < self.hold_time:
            return None
        ctx.memory["report"] = Report("push", "done", f"{value:.2f} N held for {self.hold_time} s")
        return "report_push"


@kernel_factory
def reach_and_push(
    me: str,
    edp: str,
    goal: list[float],
    speed: float = 0.5,
    push_axis: int = 2,
    push_force: float | None = None,
    force_topic: str | None = None,
    mp: str | None = None,
    deadline: float = 0.2,
) -> Kernel:
    """ECP: on "reach" ramp to goal and report; on "push" (if given a force) push and report.

    force_topic: where the force VSP publishes this arm's wrist wrench (the feedback). With `mp`
    it watches the MP (heartbeat `deadline`, s) and holds by itself when the MP is lost."""
    topic = f"{me}/command"
    behaviours: list[Behaviour] = [
        Await(topic, "reach", "reach", "wait_reach"),
        Reach(edp, goal, speed, me=me),
        Tell(me, "wait_push" if push_force is not None else "idle", "report_reach"),
        HoldStill("idle"),
    ]
    subscriptions: dict[str, type | tuple[type, ...]] = {
        topic: Command,
        f"{edp}/state": JointState,
        "ecp/command": Command,
    }
    if push_force is not None:
        if not force_topic:
            raise ValueError(f"ECP {me}: a push needs force feedback; name the force VSP's topic (force_topic)")
        behaviours += [
            Await(topic, "push", "push", "wait_push"),
            Push(edp, force_topic, push_axis, push_force),
            Tell(me, "idle", "report_push"),
        ]
        subscriptions[force_topic] = Wrench
    behaviours.append(Orphaned(edp))
    return Kernel(behaviours, subscriptions=subscriptions, **_watching(mp, deadline, "orphaned", me))


@dataclass
class Stage:
    """MP behaviour: command every ECP of this stage, wait for all their reports.

    The command is repeated every `repeat` seconds until every ECP has
    reported: over Zenoh an ECP that is still starting would miss a single
    message (publish/subscribe keeps no history), and a repeat is harmless
    to an ECP that has moved on."""

    ecps: list[str]
    command: str
    following: str
    name: str
    repeat: float = 0.1
    control: str = ""  # the MP's own command topic: a "stop" there ends the stage in "safe"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["task"], ctx.memory["last_sent"] = self.command, -float("inf")

    def step(self, ctx: Context):
        if ctx.now - ctx.memory["last_sent"] < self.repeat:
            return []
        ctx.memory["last_sent"] = ctx.now
        return [(f"{e}/command", Command(self.command)) for e in self.ecps if not _reported(ctx, e, self.command)]

    def terminal(self, ctx: Context):
        order = ctx.latest(self.control) if self.control else None
        if isinstance(order, Command) and order.name == "stop":
            ctx.memory["why"] = f"stop requested by {ctx.inputs[self.control][0].sender}"
            return "safe"
        return self.following if all(_reported(ctx, e, self.command) for e in self.ecps) else None


@dataclass
class Conclude(Quiet):
    """MP behaviour: report the whole task done (the UI waits for it), then go on."""

    me: str
    following: str
    name: str = "conclude"

    def step(self, ctx: Context):
        return [(f"report/{self.me}", Report("task", "done"))]

    def terminal(self, ctx: Context):
        return self.following


def _reported(ctx: Context, ecp: str, task: str) -> bool:
    report = ctx.latest(f"report/{ecp}")
    return isinstance(report, Report) and report.name == task and report.status == "done"


@kernel_factory
def coordinator(
    ecps: list[str],
    pusher: str | list[str],
    watch: list[str],
    deadline: float = 0.2,
    start_on: str | None = None,
    me: str = "mp",
) -> Kernel:
    """MP: the arms reach together, then the pusher (or pushers) push; safe state if a peer is lost.

    start_on: a command to wait for on `<me>/command` (the UI's start) before
    the first stage; a "stop" there during a stage ends the task in "safe"."""

    def lost(ctx: Context, peer: str) -> str:
        ctx.memory["why"] = f"peer lost: {peer}"
        return "safe"

    control = f"{me}/command"
    pushers = [pusher] if isinstance(pusher, str) else list(pusher)
    behaviours: list[Behaviour] = [
        Stage(ecps, "reach", "push", "reach", control=control),
        Stage(pushers, "push", "conclude", "push", control=control),
        Conclude(me, "finished"),
        HoldStill("finished"),
        Safe(me),
    ]
    if start_on is not None:
        behaviours.insert(0, AwaitReady(control, start_on, "reach", "wait_start", peers=tuple(watch)))
    return Kernel(
        behaviours,
        subscriptions={"report/*": Report, control: Command},
        watch={p: deadline for p in watch},
        on_peer_lost=lost,
    )
