"""The stock skill ECP: one arm's skills as behaviours, each a transition function.

It waits for a SkillOrder from the MP on `<me>/skill`, runs the behaviour
of that skill against its EDP, and reports the step done or failed on
`report/<me>` (Report name "step N"), then waits again. What each skill
does, and how it knows it is done (it senses; no step just waits a time):

* **move** (Reach, Transfer, Turn): follows the order's joint path in time
  (skills.trajectory) with velocity and acceleration feed-forward, from
  where the arm stands (a Reach or Transfer starts at the measured joints
  and goes through the planned waypoints; a Turn, made while both hands
  hold the cube, is the planned wrist motion added to where the grasp put
  the arm, so a re-grasp's correction is kept); done when
  the reference has ended and the measured joints are within
  `arrive_tolerance` of the last waypoint; failed if they are not within
  `settle_time` after it. A Turn whose torque about its axis passes
  TURN_TORQUE_LIMIT has jammed: the wrist turns back to where the turn
  began (**back_off**: the layer goes back to its detent, which frees a
  layer caught on its neighbours' chamfers) and the turn is tried again,
  JAM_RETRIES times; a turn that jams again fails, naming both.
* **grasp**: closes the fingers with the order's force; when the fingers
  have stopped (the gap still for `still_time`) on something, the pads'
  tactile frame says how deep the hand holds the cube: where the contact
  begins against where the plan has it (the order's `contact_edge`). Off by
  more than DEPTH_TOLERANCE, the ECP re-grasps (**regrasp**: opens a little,
  shifts the tool along its approach axis by the difference, closes again),
  at most MAX_REGRASPS times; done when the depth is right; failed if the
  fingers close on nothing or the depth stays wrong. The cube drifts a
  millimetre or two in the hands over many handovers; unchecked, fingertips
  meant for one layer reach into the next and drag it.
* **release**: opens; done when the gap is back to the open gap.
* **hold**: yields along the order's compliant axes (the rest held) for as
  long as the partner's skill runs: it ends when the MP says the steps it
  runs beside are over (Command "end_hold" on `<me>/command`), and the arm
  is then stiff again where it stands (a compliant arm left to itself
  would drift).

While the arm holds something (from a Grasp done to its Release), every
period checks the grip, in a step or between steps: the jaws' tactile slip
over SLIP_LIMIT, or the fingers closing LOST_GAP past the gap they grasped
at, fails the step (or, between steps, sends a "monitor" report) naming the
grasp. Each report carries the step's peak wrist force and torque and
tactile slip.

The ECP watches the MP's heartbeat: when it is lost the arm holds where it
stands by itself and the ECP takes no more orders.

Every behaviour fails on the order's timeout, and a "hold" Command on
`ecp/command` (the MP's safe state) ends it as interrupted: an interrupted
skill never reports done.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..skills.trajectory import JointPath
from .agent import Kernel
from .behaviour import Behaviour, Context, Quiet, carried
from .messages import Command, ComplianceOrder, EffectorState, GripOrder, JointTarget, Report, SkillOrder, ToolShift
from .registry import kernel_factory

MOVES = {"Reach", "Transfer", "Turn"}
OPEN_FORCE = 20.0  # N per finger when releasing
SLIP_LIMIT = 0.003  # m of tactile slip at which a grasp counts as lost (a sound grip shows < 0.5 mm)
LOST_GAP = 0.003  # m the fingers may close beyond the gap they grasped at before the cube counts as gone
TURN_TORQUE_LIMIT = 1.0  # N·m about the turning axis: a free layer turns with 0.05–0.07, a jammed one is stopped
JAM_RETRIES = 1  # times a jammed turn is backed off to where it began and tried again
DEPTH_TOLERANCE = 0.0015  # m the tactile contact edge may lie off the planned one (the pads read to 1 mm)
TILT_SPREAD = 0.004  # m between the pads' contact edges beyond which the face sits tilted in the jaws
# (square grasps read within 1 mm); a shift along the approach cannot fix a tilt
MAX_REGRASPS = 2  # re-grasps per Grasp step before it fails
REGRASP_OPENING = 0.003  # m the fingers open beyond the grasped gap to shift the hand
STILL_SPEED = 0.02  # rad/s: below this on every joint the arm stands still
BEHAVIOUR = {**{m: "move" for m in MOVES}, "Grasp": "grasp", "Release": "release", "Hold": "hold"}


@dataclass(frozen=True)
class ArmLimits:
    velocity: np.ndarray  # rad/s per joint, what paths are timed with
    acceleration: np.ndarray  # rad/s²
    open_gap: float  # m between the fingers when open


@dataclass
class AwaitOrder(Quiet):
    me: str
    edp: str
    name: str = "idle"

    def initialise(self, ctx: Context) -> None:
        ctx.memory.setdefault("done_steps", set())

    def terminal(self, ctx: Context):
        fault = grip_fault(ctx.memory, ctx.latest_of(f"{self.edp}/state", EffectorState))
        if fault is not None:  # between steps, the grasp is still watched
            ctx.memory.pop("held")
            ctx.memory["report"] = Report("monitor", "failed", fault)
            return "tell"
        got = ctx.inputs.get(f"{self.me}/skill")
        if got is None:
            return None
        order = carried(got[1], SkillOrder)
        if order.step in ctx.memory["done_steps"] or order.step == ctx.memory.get("step"):
            return None  # a repeat of an order already carried out
        if order.skill not in BEHAVIOUR:
            ctx.memory["step"], ctx.memory["report"] = (
                order.step,
                Report(f"step {order.step}", "failed", f"{self.me} has no skill {order.skill!r}"),
            )
            return "tell"
        ctx.memory.update(step=order.step, order=order, started=ctx.now, peaks={}, regrasps=0, jams=[], turn_from=None)
        return BEHAVIOUR[order.skill]


@dataclass
class Tell(Quiet):
    """Reports the step; after a Hold, and after any step that did not end done, the arm holds
    where it stands (joint position control at its measured joints)."""

    me: str
    edp: str
    name: str = "tell"

    def step(self, ctx: Context):
        report = ctx.memory["report"]
        if report.status == "done":
            ctx.memory["done_steps"].add(ctx.memory["step"])
        order = ctx.memory.get("order")
        stop = report.status != "done" or (order is not None and order.skill == "Hold")
        stiffen = [(f"{self.edp}/compliance", ComplianceOrder([]))] if stop else []
        return stiffen + [(f"report/{self.me}", report)]

    def terminal(self, ctx: Context):
        return "idle"


def once(ctx: Context, messages: list) -> list:
    """`messages` in a behaviour's first period, nothing after: orders the EDP keeps until the next
    (the behaviour's `initialise` clears memory["sent"])."""
    if ctx.memory["sent"]:
        return []
    ctx.memory["sent"] = True
    return messages


def grip_fault(memory: dict, state: EffectorState | None) -> str | None:
    """Why the grasp this arm holds is failing (the jaws' tactile slip, or the fingers closing
    on less than they grasped), or None: checked every period while the arm holds something."""
    held = memory.get("held")
    if held is None or state is None:
        return None
    if state.slip > SLIP_LIMIT:
        return (
            f"the grasp of step {held['step']} slipped {state.slip * 1e3:.1f} mm along the jaws "
            f"(limit {SLIP_LIMIT * 1e3:.0f} mm)"
        )
    if state.closed_on_nothing or state.gap < held["gap"] - LOST_GAP:
        return (
            f"the cube left the grasp of step {held['step']}: gap {state.gap * 1e3:.1f} mm, "
            f"{held['gap'] * 1e3:.1f} mm when grasped"
        )
    return None


def _norm(v: list[float]) -> float:
    """|v| of a 3-vector: the sum of squares in order, as numpy's norm takes it (every period, on
    floats, where numpy's costs ten times as much)."""
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def _track_peaks(memory: dict, state: EffectorState | None) -> None:
    if state is None or len(state.wrench) != 6:
        return
    peaks = memory.setdefault("peaks", {})
    for key, value in (
        ("peak_force_N", _norm(state.wrench[:3])),
        ("peak_torque_Nm", _norm(state.wrench[3:])),
        ("peak_axis_torque_Nm", abs(state.wrench[5])),  # about the tool's z: a Turn's axis
        ("peak_slip_mm", state.slip * 1e3),
    ):
        peaks[key] = max(peaks.get(key, 0.0), float(value))


class SkillBehaviour(Quiet):
    """What every skill behaviour shares: the EDP's state, the timeout, the safe-state interrupt,
    the grip monitor, and the peaks a step reports."""

    me: str
    edp: str

    def state(self, ctx: Context) -> EffectorState | None:
        return ctx.latest_of(f"{self.edp}/state", EffectorState)

    def finish(self, ctx: Context, status: str, detail: str) -> str:
        values = {k: round(v, 4) for k, v in ctx.memory.get("peaks", {}).items()}
        if ctx.memory.get("regrasps"):
            values["regrasps"] = float(ctx.memory["regrasps"])
        if ctx.memory.get("jams"):
            values["jam_retries"] = float(min(len(ctx.memory["jams"]), JAM_RETRIES))
        ctx.memory["report"] = Report(f"step {ctx.memory['step']}", status, detail, values)
        return "tell"

    def interrupted(self, ctx: Context) -> str | None:
        command = ctx.inputs.get("ecp/command")
        order = ctx.memory["order"]
        state = self.state(ctx)
        _track_peaks(ctx.memory, state)
        if (
            command is not None
            and carried(command[1], Command).name == "hold"
            and command[0].stamp >= ctx.memory["started"]
        ):
            return self.finish(ctx, "interrupted", f"{order.skill} stopped by the MP's hold")
        allowed = order.timeout * (1 + len(ctx.memory.get("jams", ())))  # each retry has the order's time again
        if ctx.now - ctx.memory["started"] > allowed:
            return self.finish(ctx, "failed", f"{order.skill}: no result within {allowed:.1f} s")
        fault = grip_fault(ctx.memory, state)
        if fault is not None:
            return self.finish(ctx, "failed", fault)
        return None


def from_measured(order: SkillOrder, state: EffectorState | None) -> list:
    """The order's waypoints from where the arm stands: a Turn's planned motion added to the
    measured joints, a Reach's or Transfer's waypoints after the measured joints."""
    path = np.asarray(order.path, float)
    if state is None or len(path) == 0:
        return path.tolist()
    q = np.asarray(state.q, float)
    if order.skill == "Turn":
        return (path + (q - path[0])).tolist()
    return [q.tolist(), *(path[1:] if len(path) > 1 else path).tolist()]


@dataclass
class Move(SkillBehaviour):
    me: str
    edp: str
    limits: ArmLimits
    arrive_tolerance: float = 0.01  # rad
    settle_time: float = 1.0  # s after the reference ends
    name: str = "move"

    def initialise(self, ctx: Context) -> None:
        order, state = ctx.memory["order"], self.state(ctx)
        if order.skill == "Turn" and ctx.memory["turn_from"] is None and state is not None:
            ctx.memory["turn_from"] = list(state.q)
        path = from_measured(order, state)
        ctx.memory["path"] = JointPath.through(path, self.limits.velocity, self.limits.acceleration)
        ctx.memory["stiff_sent"] = False
        ctx.memory["moving_since"] = ctx.now

    def step(self, ctx: Context):
        path: JointPath = ctx.memory["path"]
        q, qd, qdd = path.sample(ctx.now - ctx.memory["moving_since"])
        out = [] if ctx.memory["stiff_sent"] else [(f"{self.edp}/compliance", ComplianceOrder([]))]
        ctx.memory["stiff_sent"] = True
        return out + [(f"{self.edp}/target", JointTarget(q, qd, qdd))]

    def terminal(self, ctx: Context):
        stop = self.interrupted(ctx)
        if stop:
            return stop
        path: JointPath = ctx.memory["path"]
        elapsed = ctx.now - ctx.memory["moving_since"]
        state = self.state(ctx)
        if (
            ctx.memory["order"].skill == "Turn"
            and state is not None
            and len(state.wrench) == 6
            and abs(state.wrench[5]) > TURN_TORQUE_LIMIT
        ):
            jams = ctx.memory["jams"]
            jams.append(f"{abs(state.wrench[5]):.2f} N·m after {elapsed:.2f} s")
            if len(jams) <= JAM_RETRIES:
                return "back_off"
            return self.finish(
                ctx,
                "failed",
                f"the layer jammed: {'; again, backed off and retried: '.join(jams)} "
                f"about the turning axis (limit {TURN_TORQUE_LIMIT} N·m)",
            )
        if elapsed < path.duration or state is None:
            return None
        error = float(np.abs(np.asarray(state.q) - path.end).max())
        if error <= self.arrive_tolerance:
            return self.finish(
                ctx,
                "done",
                f"arrived {error:.4f} rad from the goal in {elapsed:.2f} s (reference {path.duration:.2f} s)",
            )
        if elapsed > path.duration + self.settle_time:
            return self.finish(
                ctx, "failed", f"{error:.4f} rad from the goal {self.settle_time:.1f} s after the reference ended"
            )
        return None


@dataclass
class BackOff(SkillBehaviour):
    """A jammed Turn: the wrist goes back to where the turn began, then the turn is tried again."""

    me: str
    edp: str
    limits: ArmLimits
    arrive_tolerance: float = 0.01  # rad
    settle_time: float = 1.0  # s after the reference ends
    name: str = "back_off"

    def initialise(self, ctx: Context) -> None:
        state = self.state(ctx)
        here = ctx.memory["turn_from"] if state is None else list(state.q)
        ctx.memory["back"] = JointPath.through(
            [here, ctx.memory["turn_from"]], self.limits.velocity, self.limits.acceleration
        )
        ctx.memory["backing_since"] = ctx.now

    def step(self, ctx: Context):
        q, qd, qdd = ctx.memory["back"].sample(ctx.now - ctx.memory["backing_since"])
        return [(f"{self.edp}/target", JointTarget(q, qd, qdd))]

    def terminal(self, ctx: Context):
        stop = self.interrupted(ctx)
        if stop:
            return stop
        back: JointPath = ctx.memory["back"]
        elapsed, state = ctx.now - ctx.memory["backing_since"], self.state(ctx)
        if elapsed < back.duration or state is None:
            return None
        error = float(np.abs(np.asarray(state.q) - back.end).max())
        if error <= self.arrive_tolerance:
            return "move"
        if elapsed > back.duration + self.settle_time:
            return self.finish(
                ctx,
                "failed",
                f"the layer jammed ({ctx.memory['jams'][0]}) and the wrist could not "
                f"turn back: {error:.4f} rad from where the turn began",
            )
        return None


@dataclass
class Grasp(SkillBehaviour):
    me: str
    edp: str
    still_time: float = 0.05  # s the gap must stay within still_gap
    still_gap: float = 1e-4  # m
    name: str = "grasp"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["sent"], ctx.memory["still"] = False, None

    def step(self, ctx: Context):
        return once(
            ctx,
            [
                (f"{self.edp}/compliance", ComplianceOrder([])),
                (f"{self.edp}/grip", GripOrder(ctx.memory["order"].grip_force)),
            ],
        )

    def terminal(self, ctx: Context):
        stop = self.interrupted(ctx)
        if stop:
            return stop
        state = self.state(ctx)
        if state is None or ctx.now - ctx.memory["started"] < 0.02:
            return None
        if state.closed_on_nothing:
            return self.finish(ctx, "failed", f"closed on nothing (gap {state.gap * 1e3:.1f} mm)")
        still = ctx.memory["still"]
        if still is None or abs(state.gap - still[0]) > self.still_gap:
            ctx.memory["still"] = (state.gap, ctx.now)
            return None
        if ctx.now - still[1] < self.still_time or state.grip_force < 0.9 * ctx.memory["order"].grip_force:
            return None
        return self._check_depth(ctx, state, still[1])

    def _check_depth(self, ctx: Context, state: EffectorState, still_since: float) -> str | None:
        """Done if the tactile frame (one taken since the fingers stopped) puts the cube where the
        plan holds it; else a re-grasp, or failed when the re-grasps are spent."""
        expected = ctx.memory["order"].contact_edge
        depth = ""
        if expected > 0:
            if state.tactile_time < still_since:
                return None  # wait for a frame of the grasp as it is now
            if state.contact_edge is None:
                return self.finish(ctx, "failed", "the pads do not both touch what the fingers closed on")
            error = state.contact_edge - expected
            spread = state.contact_spread or 0.0
            if spread > TILT_SPREAD:
                depth = (
                    f", tilted between the jaws (the pads' contact begins {spread * 1e3:.0f} mm apart): "
                    "depth not corrected"
                )
            elif abs(error) > DEPTH_TOLERANCE:
                if ctx.memory["regrasps"] >= MAX_REGRASPS:
                    return self.finish(
                        ctx,
                        "failed",
                        f"held {error * 1e3:+.1f} mm off the planned depth after {MAX_REGRASPS} re-grasps",
                    )
                ctx.memory["regrasps"] += 1
                ctx.memory["shift"] = [0.0, 0.0, error]
                return "regrasp"
            else:
                depth = f", {error * 1e3:+.1f} mm from the planned depth"
        ctx.memory["held"] = {"gap": state.gap, "step": ctx.memory["step"]}
        retries = f" after {ctx.memory['regrasps']} re-grasp(s)" if ctx.memory["regrasps"] else ""
        return self.finish(
            ctx, "done", f"holding at {state.gap * 1e3:.1f} mm with {state.grip_force:.1f} N{depth}{retries}"
        )


@dataclass
class Regrasp(SkillBehaviour):
    """Opens REGRASP_OPENING beyond the grasped gap, shifts the tool along its approach axis by
    memory["shift"], and once the arm stands still goes back to grasp (which closes again)."""

    me: str
    edp: str
    name: str = "regrasp"

    def initialise(self, ctx: Context) -> None:
        state = self.state(ctx)
        ctx.memory.update(sent=False, shifted=None, opened_at=(state.gap if state else 0.0) + REGRASP_OPENING)

    def step(self, ctx: Context):
        out = once(ctx, [(f"{self.edp}/grip", GripOrder(-OPEN_FORCE))])
        state = self.state(ctx)
        if ctx.memory["shifted"] is None and state is not None and state.gap >= ctx.memory["opened_at"]:
            ctx.memory["shifted"] = ctx.now
            out.append((f"{self.edp}/shift", ToolShift(ctx.memory["shift"])))
        return out

    def terminal(self, ctx: Context):
        stop = self.interrupted(ctx)
        if stop:
            return stop
        state, shifted = self.state(ctx), ctx.memory["shifted"]
        if shifted is None or state is None or ctx.now - shifted < 0.05:
            return None
        return "grasp" if float(np.abs(state.qd).max()) < STILL_SPEED else None


@dataclass
class Release(SkillBehaviour):
    me: str
    edp: str
    limits: ArmLimits
    name: str = "release"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["sent"] = False
        ctx.memory.pop("held", None)  # letting go on purpose is not losing the cube

    def step(self, ctx: Context):
        return once(
            ctx, [(f"{self.edp}/compliance", ComplianceOrder([])), (f"{self.edp}/grip", GripOrder(-OPEN_FORCE))]
        )

    def terminal(self, ctx: Context):
        stop = self.interrupted(ctx)
        if stop:
            return stop
        state = self.state(ctx)
        if state is not None and state.gap >= self.limits.open_gap - 1e-3:
            return self.finish(ctx, "done", f"open at {state.gap * 1e3:.1f} mm")
        return None


@dataclass
class Hold(SkillBehaviour):
    me: str
    edp: str
    name: str = "hold"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["sent"] = False

    def step(self, ctx: Context):
        return once(ctx, [(f"{self.edp}/compliance", ComplianceOrder(list(ctx.memory["order"].compliant)))])

    def terminal(self, ctx: Context):
        stop = self.interrupted(ctx)
        if stop:
            return stop
        command = ctx.inputs.get(f"{self.me}/command")
        if (
            command is None
            or carried(command[1], Command).name != "end_hold"
            or command[0].stamp < ctx.memory["started"]
        ):
            return None
        axes = " ".join(ctx.memory["order"].compliant) or "none"
        return self.finish(
            ctx, "done", f"held, compliant along {axes}, for {ctx.now - ctx.memory['started']:.2f} s; stiff again"
        )


@dataclass
class Orphaned(Quiet):
    """The MP is gone: hold where the arm stands, say so, and take no more orders (a restart
    of the task is a new system)."""

    me: str
    edp: str
    name: str = "orphaned"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["sent"] = False

    def step(self, ctx: Context):
        out = once(ctx, [(f"{self.edp}/compliance", ComplianceOrder([]))])
        if out:
            ctx.note(f"{self.me}: {ctx.memory['why']}; holding where the arm stands")
        return out


@kernel_factory
def skill_ecp(
    me: str,
    edp: str,
    velocity: list[float],
    acceleration: list[float],
    open_gap: float,
    mp: str = "mp",
    deadline: float = 0.2,
) -> Kernel:
    """An ECP for one arm: `velocity` and `acceleration` (per joint) time its paths; it watches
    `mp` (heartbeat `deadline`, s) and holds by itself when the MP is lost."""
    limits = ArmLimits(np.asarray(velocity, float), np.asarray(acceleration, float), float(open_gap))
    behaviours: list[Behaviour] = [
        AwaitOrder(me, edp),
        Move(me, edp, limits),
        BackOff(me, edp, limits),
        Grasp(me, edp),
        Regrasp(me, edp),
        Release(me, edp, limits),
        Hold(me, edp),
        Tell(me, edp),
        Orphaned(me, edp),
    ]

    def lost(ctx: Context, peer: str) -> str:
        ctx.memory["why"] = f"lost the MP ({peer})"
        return "orphaned"

    return Kernel(
        behaviours,
        subscriptions={
            f"{me}/skill": SkillOrder,
            f"{edp}/state": EffectorState,
            "ecp/command": Command,
            f"{me}/command": Command,
        },
        watch={mp: deadline},
        on_peer_lost=lost,
    )
