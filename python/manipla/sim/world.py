"""A work cell described by a system file: one MuJoCo world and its arms' drivers.

Every agent of one process that names an arm (the EDP that drives it, the
VSPs that sense it) reads and drives the *same* MjModel/MjData, so two arms
can touch one object and every sensor sees the same instant. The world is
not an agent: the loop that runs the agents (``System`` in-process,
``RealtimeRunner`` in a process of its own) steps it once per cycle after
every agent has ticked, so an order given at t acts from t on and a reading
taken at t is the state at t, whatever order the agents tick in.

The section (YAML)::

    world:
      arms:    [{name: edp1, robot: irp6_5dof, base_m: [x, y, z], yaw_deg: 0, q0_rad: [...]}, ...]
      blocks:  [{name: block, centre_m: [x, y, z], half_extents_m: [a, b, c]}]   # fixed
      objects: [{name: cube, centre_m: [...], half_extents_m: [...], mass_kg: 0.3}]  # free, graspable
      camera:  {eye_m: [x, y, z], target_m: [x, y, z]}

An arm is named after the EDP that drives it; ``yaw_deg`` turns its base
about the vertical. The names before the units were in them (``base``,
``yaw``, ``q0``, ``centre``, ``mass``, ``eye``, ...) are still read, with a
warning; the schema is manipla.agents.systemfile's WORLD_SCHEMA.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from typing import TypedDict

import numpy as np

from ..agents.systemfile import check_world, normalise_world
from ..core import InputError
from .edp import EffectorDriver
from .scene import Box, DualArmScene


class WorldSpecError(InputError):
    """A world section that cannot be built; the message names the entry and field."""


class _View(TypedDict, total=False):
    """The scene camera, where the section places it (DualArmScene.build's defaults otherwise)."""

    camera_eye: list[float]
    camera_target: list[float]


def _base(entry: dict) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = entry.get("base_m", [0, 0, 0])
    yaw = np.radians(float(entry.get("yaw_deg", 0.0)))
    pose[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    return pose


def _box(entry: dict, movable: bool) -> Box:
    pose = np.eye(4)
    pose[:3, 3] = entry["centre_m"]
    half = [float(v) for v in entry["half_extents_m"]]
    return Box(entry["name"], half, pose, mass=float(entry["mass_kg"]) if movable else None)


@dataclass
class World:
    scene: DualArmScene
    drivers: dict[str, EffectorDriver]

    @classmethod
    def from_spec(cls, spec: dict, arms: Collection[str] | None = None) -> World:
        """Build the section; ``arms`` keeps only those arms (one process's share of the cell)."""
        spec = normalise_world(spec, WorldSpecError)
        check_world(spec, WorldSpecError)
        entries = [a for a in spec.get("arms", []) if arms is None or a["name"] in arms]
        if not entries:
            raise WorldSpecError(
                "world.arms: no arm to simulate here"
                if arms is None or not arms
                else f"world.arms: none of {sorted(arms)} is an arm of the world"
            )
        blocks = [_box(b, False) for b in spec.get("blocks", [])]
        objects = [_box(o, True) for o in spec.get("objects", [])]
        camera = spec.get("camera") or {}
        view: _View = (
            {}
            if not camera
            else {
                "camera_eye": [float(v) for v in camera["eye_m"]],
                "camera_target": [float(v) for v in camera["target_m"]],
            }
        )
        scene = DualArmScene.build(
            [(a.get("robot", "irp6_5dof"), _base(a), a["name"]) for a in entries],
            objects=objects,
            blocks=blocks,
            **view,
        )
        for a in entries:
            if "q0_rad" in a:
                scene.set_joints(a["name"], a["q0_rad"])
        return cls(scene, {a["name"]: EffectorDriver(scene, a["name"]) for a in entries})

    def driver(self, arm: str) -> EffectorDriver:
        if arm not in self.drivers:
            raise ValueError(
                f"no arm {arm!r} in this world (arms here: {', '.join(self.drivers)}); "
                "an agent that senses or drives an arm must run where the arm's world is"
            )
        return self.drivers[arm]

    def step(self, dt: float) -> None:
        self.scene.step(dt)
