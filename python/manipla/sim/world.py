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
      arms:    [{name: edp1, robot: irp6_5dof, base: [x, y, z], yaw: 0, q0: [...]}, ...]
      blocks:  [{name: block, centre: [x, y, z], half_extents: [a, b, c]}]   # fixed
      objects: [{name: cube, centre: [...], half_extents: [...], mass: 0.3}]  # free, graspable
      camera:  {eye: [x, y, z], target: [x, y, z]}

An arm is named after the EDP that drives it; ``yaw`` is in degrees about
the vertical.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from typing import TypedDict

import numpy as np

from ..core import InputError
from .edp import EffectorDriver
from .scene import Box, DualArmScene

ARM_KEYS = {"name", "robot", "base", "yaw", "q0"}
BOX_KEYS = {"name", "centre", "half_extents", "mass"}


class WorldSpecError(InputError):
    """A world section that cannot be built; the message names the entry and field."""


class _View(TypedDict, total=False):
    """The scene camera, where the section places it (DualArmScene.build's defaults otherwise)."""

    camera_eye: list[float]
    camera_target: list[float]


def _numbers(value, length: int, where: str) -> list[float]:
    if (
        not isinstance(value, (list, tuple))
        or len(value) != length
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    ):
        raise WorldSpecError(f"{where}: expected a list of {length} numbers, got {value!r}")
    return [float(v) for v in value]


def _entries(spec: dict, key: str, allowed: set[str]) -> list[dict]:
    entries = spec.get(key, [])
    if not isinstance(entries, list):
        raise WorldSpecError(f"world.{key}: expected a list, got {type(entries).__name__}")
    for i, entry in enumerate(entries):
        if not isinstance(entry, dict) or "name" not in entry:
            raise WorldSpecError(f"world.{key}[{i}]: expected a mapping with a 'name'")
        unknown = set(entry) - allowed
        if unknown:
            raise WorldSpecError(
                f"world.{key}[{i}] ({entry['name']}): unknown field(s) {sorted(unknown)}; allowed: {sorted(allowed)}"
            )
    return entries


def _base(entry: dict, where: str) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = _numbers(entry.get("base", [0, 0, 0]), 3, f"{where}.base")
    yaw = np.radians(float(entry.get("yaw", 0.0)))
    pose[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    return pose


def _box(entry: dict, where: str, movable: bool) -> Box:
    pose = np.eye(4)
    pose[:3, 3] = _numbers(entry.get("centre"), 3, f"{where}.centre")
    half = _numbers(entry.get("half_extents"), 3, f"{where}.half_extents")
    if movable and "mass" not in entry:
        raise WorldSpecError(f"{where}: an object needs a mass (kg)")
    if not movable and "mass" in entry:
        raise WorldSpecError(f"{where}: a block is fixed and takes no mass (make it an object)")
    return Box(entry["name"], half, pose, mass=float(entry["mass"]) if movable else None)


@dataclass
class World:
    scene: DualArmScene
    drivers: dict[str, EffectorDriver]

    @classmethod
    def from_spec(cls, spec: dict, arms: Collection[str] | None = None) -> World:
        """Build the section; ``arms`` keeps only those arms (one process's share of the cell)."""
        if not isinstance(spec, dict):
            raise WorldSpecError(f"world: expected a mapping, got {type(spec).__name__}")
        unknown = set(spec) - {"arms", "blocks", "objects", "camera"}
        if unknown:
            raise WorldSpecError(f"world: unknown section(s) {sorted(unknown)}")
        entries = [a for a in _entries(spec, "arms", ARM_KEYS) if arms is None or a["name"] in arms]
        if not entries:
            raise WorldSpecError(
                "world: no arm to simulate here"
                if arms is None or not arms
                else f"world: none of {sorted(arms)} is an arm of the world"
            )
        blocks = [_box(b, f"world.blocks[{i}]", False) for i, b in enumerate(_entries(spec, "blocks", BOX_KEYS))]
        objects = [_box(o, f"world.objects[{i}]", True) for i, o in enumerate(_entries(spec, "objects", BOX_KEYS))]
        camera = spec.get("camera", {})
        view: _View = (
            {}
            if not camera
            else {
                "camera_eye": _numbers(camera.get("eye"), 3, "world.camera.eye"),
                "camera_target": _numbers(camera.get("target"), 3, "world.camera.target"),
            }
        )
        scene = DualArmScene.build(
            [(a.get("robot", "irp6_5dof"), _base(a, f"world.arms[{a['name']}]"), a["name"]) for a in entries],
            objects=objects,
            blocks=blocks,
            **view,
        )
        for a in entries:
            if "q0" in a:
                scene.set_joints(a["name"], a["q0"])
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
