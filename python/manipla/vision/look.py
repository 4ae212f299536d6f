"""Looking at the simulated cell: the vision cameras' frames of its cube, then Localize on them.

This is the sensor side: it renders the world (never reads the cube's
state); `localize` sees only the frames and their calibration.
"""

from __future__ import annotations

import numpy as np

from ..rubik.execute.world import CellWorld
from .geometry import CubeGeometry
from .lighting import LIGHTINGS, Lighting
from .localize import localize
from .result import LocalizeResult
from .views import Frame, render_views


def look(world: CellWorld, lighting: Lighting = LIGHTINGS["bright"], noise: float = 4.0,
         size: tuple[int, int] = (320, 240), rng: np.random.Generator | None = None) -> list[Frame]:
    """The six vision cameras' frames of the cube on the cell's stand."""
    scene = world.scene
    return render_views(scene.model, scene.data, world.cell.stand, world.cell.cube_size, size,
                        lighting, noise, rng)


def see(world: CellWorld, **options) -> tuple[list[Frame], LocalizeResult]:
    """Frames of the cell's cube (`look`'s options) and what Localize reads in them."""
    frames = look(world, **options)
    return frames, localize(frames, CubeGeometry(world.cell.cube_size))
