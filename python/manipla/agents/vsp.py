"""Virtual sensor kernels (role VSP): the wrist force/torque sensor and a camera.

A VSP turns what a sensor of the simulated cell reads into messages on its
own topic, so whoever needs the reading (the pushing ECP, a recorder)
subscribes to the sensor, not to the EDP that happens to drive the arm.
Both read the world they are given: in-process the system's one shared
world; on Zenoh the world of their process, so a VSP runs in the process of
the arm it senses (`process:` in the system file; see launcher).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from .agent import Kernel
from .behaviour import DONE, Context, Quiet
from .messages import Image, Report, Wrench
from .registry import kernel_factory

if TYPE_CHECKING:  # the simulation (MuJoCo) is imported only where a VSP is made
    from ..sim.render_thread import InlineRender, RenderThread
    from ..sim.world import World


def _needs(world: World | None, me: str, what: str) -> World:
    if world is None:
        raise ValueError(f"VSP {me}: {what} needs the system's simulated world (a 'world' section in the system file)")
    return world


@dataclass
class SenseWrench(Quiet):
    """Publish the arm's wrist wrench (tool frame, gravity compensated: sim.sensors) each period."""

    topic: str
    world: World
    arm: str
    name: str = "sense"

    def step(self, ctx: Context):
        from ..sim import wrist_wrench

        scene = self.world.scene
        wrench = wrist_wrench(scene.model, scene.data, scene.arm(self.arm))
        return [(self.topic, Wrench(wrench[:3].tolist(), wrench[3:].tolist()))]


@kernel_factory
def force_vsp(me: str, arm: str, world: World | None = None) -> Kernel:
    """The F/T sensor at `arm`'s wrist, published on `<me>/wrench`."""
    world = _needs(world, me, "a wrist force sensor")
    world.driver(arm)  # fails here, at start-up, if the arm is not in this world
    return Kernel([SenseWrench(f"{me}/wrench", world, arm)])


@dataclass
class Snap(Quiet):
    """Each period, hand the cell's state to the renderer and publish the frame it has finished.

    On the wall clock the renderer draws on its own thread (sim.render_thread),
    so a frame that takes longer than a period is published on a later one
    and the loop never waits for it; on simulated time it draws at once."""

    topic: str
    world: World
    renderer: RenderThread | InlineRender
    name: str = "snap"

    def step(self, ctx: Context):
        self.renderer.submit(self.world.scene.data)
        frame = self.renderer.take()
        if frame is None:
            return []
        height, width, _ = frame.shape
        return [(self.topic, Image(width, height, "rgb8", frame.tobytes(), self.renderer.camera))]


@dataclass
class Unavailable(Quiet):
    """No offscreen GL on this host: report it once and stop; a missing sensor is a
    condition of the host, not a fault of the kernel, so the rest of the system goes on."""

    me: str
    reason: str
    name: str = "unavailable"

    def step(self, ctx: Context):
        ctx.note(f"{self.me}: camera unavailable: {self.reason}")
        return [(f"report/{self.me}", Report("camera", "unavailable", self.reason))]

    def terminal(self, ctx: Context):
        return DONE


@kernel_factory
def camera_vsp(
    me: str,
    world: World | None = None,
    width: int = 160,
    height: int = 120,
    camera: str = "overview",
    wall_clock: bool = False,
) -> Kernel:
    """Frames of a scene camera from MuJoCo's offscreen renderer, on `<me>/image`; drawn on a
    thread of their own when the loop runs on the wall clock (the launcher says so)."""
    from ..sim import RenderingUnavailable
    from ..sim.render_thread import InlineRender, RenderThread

    world = _needs(world, me, "a camera")
    try:
        renderer = (RenderThread if wall_clock else InlineRender)(world.scene.model, width, height, camera)
    except RenderingUnavailable as exc:
        return Kernel([Unavailable(me, str(exc))])
    return Kernel([Snap(f"{me}/image", world, renderer)])
