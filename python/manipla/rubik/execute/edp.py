"""The EDP of one arm of the simulated Rubik cell: joints, fingers and compliance on MuJoCo.

Each period it takes the newest orders — a joint target with feed-forward
(position control), a grip (close with a force, or open), a compliance
order (yield with zero force along some axes of the tool frame, hold the
others, in the task-frame hybrid law; or back to holding the joints) — and
publishes the arm's joints, its wrist wrench and its gripper's gap, force and
tactile slip, and, while the fingers hold something, where the pads' contact
begins (a tactile frame every TACTILE_PERIOD). A tool shift (a re-grasp's
correction) moves the tool by a few millimetres under task-frame position
control and holds it there. An order it
cannot carry out (a target outside the joint range, a grip beyond the
fingers' force) is logged and ignored: the arm keeps its last good order.
It watches its ECP: when the ECP is lost the arm holds where it stands by
itself and takes no more orders.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ...agents.agent import Kernel
from ...agents.behaviour import M, Context, carried
from ...agents.messages import ComplianceOrder, EffectorState, GripOrder, JointTarget, ToolShift
from ...agents.registry import kernel_factory
from ...sim import AXES, FORCE, POSITION, EffectorDriver, HybridGains, TaskFrameCommand
from ...sim.gripper import Gripper
from .world import CellWorld

# The compliant hold: the law's position axes at 30 rad/s, but the turning axis (rz) stiffer, since
# it takes the turning torque through the arm's light wrist.
HOLD_GAINS = HybridGains(bandwidth=np.array([30.0, 30.0, 30.0, 30.0, 30.0, 120.0]))
TACTILE_PERIOD = 0.05  # s between tactile frames while the fingers hold something (one costs ~1 ms)
MAX_SHIFT = 0.01  # m: a re-grasp corrects millimetres; a longer shift is refused


@dataclass
class Drive:
    name_: str
    driver: EffectorDriver
    gripper: Gripper
    model: mujoco.MjModel
    data: mujoco.MjData
    name: str = "drive"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["seen"] = {}
        ctx.memory["tactile"] = (None, None, -1.0)

    def _new(self, ctx: Context, topic: str, kind: type[M]) -> M | None:
        """The order on `topic` if it is new since the last period (None if not)."""
        got = ctx.inputs.get(f"{self.name_}/{topic}")
        if got is None or ctx.memory["seen"].get(topic) == got[0].seq:
            return None
        ctx.memory["seen"][topic] = got[0].seq
        return carried(got[1], kind)

    def step(self, ctx: Context):
        compliance = self._new(ctx, "compliance", ComplianceOrder)
        if compliance is not None:
            self._comply(compliance.axes)
        target = self._new(ctx, "target", JointTarget)
        if target is not None:
            try:
                self.driver.move_joints(target.q, target.qd or None, target.qdd or None)
            except ValueError as exc:
                ctx.note(f"{self.name_}: target refused: {exc}")
        shift = self._new(ctx, "shift", ToolShift)
        if shift is not None:
            self._shift(ctx, shift.shift)
        grip = self._new(ctx, "grip", GripOrder)
        if grip is not None:
            try:
                self.gripper.close(self.data, grip.force) if grip.force > 0 else self.gripper.open(
                    self.data, -grip.force
                )
            except ValueError as exc:
                ctx.note(f"{self.name_}: grip refused: {exc}")
        return [self.state_message(ctx)]

    def state_message(self, ctx: Context):
        q, qd = self.driver.joints()
        fingers = self.gripper.read(self.data)
        edge, spread, taken = self._tactile(ctx)
        return (
            f"{self.name_}/state",
            EffectorState(
                q.tolist(),
                qd.tolist(),
                fingers.gap,
                fingers.force,
                fingers.closed_on_nothing,
                fingers.slip,
                self.driver.wrench().tolist(),
                edge,
                spread,
                taken,
            ),
        )

    def _tactile(self, ctx: Context) -> tuple[float | None, float | None, float]:
        """The latest tactile frame's contact edge and spread and its time (a new frame every
        TACTILE_PERIOD while the fingers are closed; none while they are open)."""
        if not self.gripper.closing:
            ctx.memory["tactile"] = (None, None, -1.0)
        elif ctx.now - ctx.memory["tactile"][2] >= TACTILE_PERIOD - 1e-9:
            frame = self.gripper.feel(self.model, self.data)
            ctx.memory["tactile"] = (frame.edge, frame.spread, ctx.now)
        return ctx.memory["tactile"]

    def _shift(self, ctx: Context, shift: list[float]) -> None:
        if len(shift) != 3 or not np.all(np.isfinite(shift)) or np.linalg.norm(shift) > MAX_SHIFT:
            ctx.note(f"{self.name_}: tool shift refused: {shift} is not three finite numbers within {MAX_SHIFT} m")
            return
        pose = self.driver.state().tool_pose
        target = pose.copy()
        target[:3, 3] += pose[:3, :3] @ np.asarray(shift, float)
        self.driver.gains = HybridGains()
        self.driver.task(TaskFrameCommand(pose, (POSITION,) * 6, target, np.zeros(6)))

    def _comply(self, axes: list[str]) -> None:
        if not axes:
            self.driver.gains = HybridGains()
            self.driver.hold()
            return
        pose = self.driver.state().tool_pose
        selection = tuple(FORCE if axis in axes else POSITION for axis in AXES)
        self.driver.gains = HOLD_GAINS
        self.driver.task(TaskFrameCommand(pose, selection, pose, np.zeros(6)))

    def terminal(self, ctx: Context):
        return None


@dataclass
class Stopped:
    """The ECP is gone: the arm holds where it stands (position control at its measured joints),
    the fingers keep their grip, orders are ignored; the state is still published."""

    drive: Drive
    name: str = "stopped"

    def initialise(self, ctx: Context) -> None:
        self.drive.driver.gains = HybridGains()
        self.drive.driver.hold()
        ctx.note(f"{self.drive.name_}: {ctx.memory['why']}; holding where the arm stands")

    def step(self, ctx: Context):
        return [self.drive.state_message(ctx)]

    def terminal(self, ctx: Context):
        return None


@kernel_factory
def cell_edp(name: str, arm: int, world: CellWorld, ecp: str | None = None, deadline: float = 0.2) -> Kernel:
    """The EDP of arm `arm` (0 or 1) of a CellWorld; with `ecp`, it watches that ECP (heartbeat
    `deadline`, s) and holds by itself when the ECP is lost."""
    drive = Drive(name, world.drivers[arm], world.grippers[arm], world.scene.model, world.scene.data)

    def lost(ctx: Context, peer: str) -> str:
        ctx.memory["why"] = f"lost its ECP ({peer})"
        return "stopped"

    return Kernel(
        [drive, Stopped(drive)],
        subscriptions={
            f"{name}/target": JointTarget,
            f"{name}/grip": GripOrder,
            f"{name}/compliance": ComplianceOrder,
            f"{name}/shift": ToolShift,
        },
        watch={ecp: deadline} if ecp else {},
        on_peer_lost=lost if ecp else None,
    )
