import numpy as np
import pytest

from manipla.cube import Cube
from manipla.rubik.cell import load_cell
from manipla.rubik.execute.world import CellWorld
from manipla.sim import RenderingUnavailable
from manipla.sim.gl import select_backend
from manipla.vision import LIGHTINGS, see

SEEDS = (11, 12)
NOISE = 6.0


@pytest.fixture(scope="session")
def cell():
    return load_cell(None)


@pytest.fixture(scope="session")
def rendering():
    try:
        select_backend()
    except RenderingUnavailable as exc:
        pytest.skip(f"offscreen rendering unavailable: {exc}")


@pytest.fixture(scope="session")
def sightings(cell, rendering):
    """(seed, lighting) -> (world, frames, result): each state rendered once per lighting, with noise."""
    out = {}
    for seed in SEEDS:
        world = CellWorld.build(cell, Cube.random(seed).facelets)
        for name, lighting in LIGHTINGS.items():
            frames, result = see(world, lighting=lighting, noise=NOISE, rng=np.random.default_rng(seed))
            out[seed, name] = (world, frames, result)
    return out
