"""Lighting set-ups of the simulated cell, for testing vision under varied light.

A set-up changes the scene's lights (diffuse, ambient, direction) and the
renderer's headlight, and is undone afterwards: the world's model is the
one the run uses.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class Lighting:
    name: str
    diffuse: tuple[float, float, float]  # the scene's lights
    ambient: tuple[float, float, float]
    direction: tuple[float, float, float]
    headlight_diffuse: float  # the light that travels with the camera
    headlight_ambient: float


LIGHTINGS = {
    "bright": Lighting("bright", (0.8, 0.8, 0.8), (0.1, 0.1, 0.1), (0, 0, -1), 0.4, 0.1),
    "dim": Lighting("dim", (0.35, 0.35, 0.35), (0.05, 0.05, 0.05), (0, 0, -1), 0.2, 0.05),
    "warm_side": Lighting("warm_side", (0.9, 0.75, 0.55), (0.12, 0.1, 0.08), (0.25, -0.15, -0.95), 0.3, 0.08),
}


@contextlib.contextmanager
def lit(model: mujoco.MjModel, lighting: Lighting, exposure: float = 1.0) -> Iterator[None]:
    """Render under `lighting` inside the block, every light scaled by `exposure` (a camera's
    exposure time scales all the light it gathers alike); the model's own lights come back after."""
    saved = (
        model.light_diffuse.copy(),
        model.light_ambient.copy(),
        model.light_dir.copy(),
        model.vis.headlight.diffuse.copy(),
        model.vis.headlight.ambient.copy(),
    )
    direction = np.asarray(lighting.direction, float)
    model.light_diffuse[:] = np.asarray(lighting.diffuse) * exposure
    model.light_ambient[:] = np.asarray(lighting.ambient) * exposure
    model.light_dir[:] = direction / np.linalg.norm(direction)
    model.vis.headlight.diffuse[:] = lighting.headlight_diffuse * exposure
    model.vis.headlight.ambient[:] = lighting.headlight_ambient * exposure
    try:
        yield
    finally:
        (
            model.light_diffuse[:],
            model.light_ambient[:],
            model.light_dir[:],
            model.vis.headlight.diffuse[:],
            model.vis.headlight.ambient[:],
        ) = saved
