"""The cube camera as a virtual sensor (role VSP): Localize on request, for the MP.

Asked with a Command("look", {"request": n}) on `<me>/command`, it looks at
the cell's cube with the vision cameras (`see`: render, read, look again
while doubtful) and answers with a CubeSeen on `<me>/seen`, repeated so a
late subscriber still gets it. On simulated time it looks at once (a look
costs no simulated time, and the run stays repeatable); on the wall clock
it looks on a thread of its own, from a copy of the simulation's state
taken in the loop, because a look takes seconds of rendering and the
agents beside it must keep their periods.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import mujoco

from ..agents.agent import Kernel
from ..agents.behaviour import Context, Quiet
from ..agents.messages import Command, CubeSeen
from ..rubik.cell import Cell
from ..rubik.execute.world import CellWorld
from .lighting import LIGHTINGS, Lighting
from .look import Viewed, see
from .result import LocalizeResult

REPEAT = 0.1  # s between repeats of the latest answer


@dataclass(frozen=True)
class _Scene:
    model: mujoco.MjModel
    data: mujoco.MjData


@dataclass(frozen=True)
class _Still:
    """What `see` reads of a world: its scene and its cell, frozen at one instant."""

    scene: _Scene
    cell: Cell


def seen_message(request: int, result: LocalizeResult) -> CubeSeen:
    """Localize's result as the VSP's answer."""
    position = [] if result.pose is None else [float(v) for v in result.pose[:3, 3]]
    margin = min(result.confidence) if result.confidence else 0.0
    return CubeSeen(
        request, result.status.value, result.reason, result.facelets or "", position, float(margin), result.looks
    )


@dataclass
class LookOnRequest(Quiet):
    me: str
    world: CellWorld
    lighting: Lighting
    noise: float
    threaded: bool
    name: str = "look_on_request"
    _answer: CubeSeen | None = field(default=None, init=False)
    _asked: int | None = field(default=None, init=False)
    _sent_at: float = field(default=-float("inf"), init=False)
    _worker: threading.Thread | None = field(default=None, init=False)

    def step(self, ctx: Context):
        order = ctx.latest(f"{self.me}/command")
        if isinstance(order, Command) and order.name == "look":
            request = int(order.args.get("request", 0))
            if request != self._asked and (self._worker is None or not self._worker.is_alive()):
                self._asked = request
                self._look(request)
        if self._answer is None or ctx.now - self._sent_at < REPEAT:
            return []
        self._sent_at = ctx.now
        return [(f"{self.me}/seen", self._answer)]

    def _look(self, request: int) -> None:
        scene = self.world.scene
        if not self.threaded:
            self._answer = self._read(self.world, request)
            return
        state = mujoco.MjData(scene.model)
        mujoco.mj_copyData(state, scene.model, scene.data)
        still = _Still(_Scene(scene.model, state), self.world.cell)
        self._worker = threading.Thread(
            target=lambda: setattr(self, "_answer", self._read(still, request)), name=f"{self.me}-look", daemon=True
        )
        self._worker.start()

    def _read(self, world: Viewed, request: int) -> CubeSeen:
        _, result = see(world, lighting=self.lighting, noise=self.noise)
        return seen_message(request, result)


def cube_camera_vsp(
    me: str, world: CellWorld, lighting: str = "bright", noise: float = 4.0, wall_clock: bool = False
) -> Kernel:
    """The vision cameras of `world`'s cell, read on request (see the module)."""
    if lighting not in LIGHTINGS:
        raise ValueError(f"lighting: {lighting!r} is not one of {', '.join(LIGHTINGS)}")
    return Kernel(
        [LookOnRequest(me, world, LIGHTINGS[lighting], float(noise), wall_clock)],
        subscriptions={f"{me}/command": Command},
    )
