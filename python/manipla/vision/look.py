"""Looking at the simulated cell: the vision cameras' frames of its cube, then Localize on them.

This is the sensor side: it renders the world (never reads the cube's
state); `localize` sees only the frames and their calibration. A reading
that is not accepted leads to another look at the views of the doubtful
stickers (all views when a face was not found), averaged with the looks
before: repeated exposures of a still cube average the sensor noise down
(σ/√n). What noise did not cause stays doubtful and is reported.
"""

from __future__ import annotations

import dataclasses
from typing import Protocol

import mujoco
import numpy as np

from ..rubik.cell import Cell
from .geometry import FACES, CubeGeometry
from .lighting import LIGHTINGS, Lighting
from .localize import MIN_MARGIN, localize
from .result import LocalizeResult, Status
from .views import Frame, render_views

LOOKS = 3


class SceneState(Protocol):
    @property
    def model(self) -> mujoco.MjModel: ...

    @property
    def data(self) -> mujoco.MjData: ...


class Viewed(Protocol):
    """What looking reads of a world: its scene's model and state, and its cell (a CellWorld, or a
    copy of one frozen at an instant)."""

    @property
    def scene(self) -> SceneState: ...

    @property
    def cell(self) -> Cell: ...


def look(
    world: Viewed,
    lighting: Lighting = LIGHTINGS["bright"],
    noise: float = 4.0,
    size: tuple[int, int] = (320, 240),
    rng: np.random.Generator | None = None,
    faces: str = FACES,
) -> list[Frame]:
    """The frames of the vision cameras aimed at `faces`, of the cube on the cell's stand."""
    scene = world.scene
    return render_views(
        scene.model, scene.data, world.cell.stand, world.cell.cube_size, size, lighting, noise, rng, faces
    )


def see(
    world: Viewed,
    looks: int = LOOKS,
    min_margin: float = MIN_MARGIN,
    lighting: Lighting = LIGHTINGS["bright"],
    noise: float = 4.0,
    size: tuple[int, int] = (320, 240),
    rng: np.random.Generator | None = None,
) -> tuple[list[Frame], LocalizeResult]:
    """Frames of the cell's cube and what Localize reads in them, looking again (up to `looks`
    looks in all) while the reading is not accepted."""
    rng = rng if rng is not None else np.random.default_rng(0)
    geometry = CubeGeometry(world.cell.cube_size)
    stacks = {f.view: [f] for f in look(world, lighting, noise, size, rng)}
    frames = [stack[0] for stack in stacks.values()]
    result = localize(frames, geometry, min_margin)
    for count in range(2, looks + 1):
        if result.accepted:
            break
        for frame in look(world, lighting, noise, size, rng, _views_to_retake(result)):
            stacks[frame.view].append(frame)
        frames = [_averaged(stack) for stack in stacks.values()]
        result = dataclasses.replace(localize(frames, geometry, min_margin), looks=count)
    return frames, result


def _views_to_retake(result: LocalizeResult) -> str:
    """The views that read the doubtful stickers; every view if a face went unseen."""
    if result.status is Status.NOT_FOUND or not result.doubtful:
        return FACES
    views = {result.faces_seen[FACES[i // 9]] for i in result.doubtful}
    return "".join(v for v in FACES if v in views)


def _averaged(stack: list[Frame]) -> Frame:
    """One frame: the mean of a view's exposures."""
    mean = np.mean([f.image.astype(float) for f in stack], axis=0)
    return Frame(stack[0].view, np.rint(mean).astype(np.uint8), stack[0].camera)
