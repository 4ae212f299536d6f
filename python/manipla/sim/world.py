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

from ..agents.systemfile import WORLD_SCHEMA, normalise_world
from ..core import InputError
from .edp import EffectorDriver
from .scene import Box, DualArmScene

ARM_KEYS = set(WORLD_SCHEMA["properties"]["arms"]["items"]["properties"])
BOX_KEYS = set(WORLD_SCHEMA["properties"]["objects"]["items"]["properties"])


class WorldSpecError(InputError):
    """A world section that cannot be built; the message names the entry and field."""


class _View(TypedDict, total=False):
    """The scene camera, where the section places it (DualArmScene.build's defaults otherwise)."""

    camera_eye: list[float]
    camera_target: list[float]


def _numbers(value, length: int, where: str, error: type[InputError] = WorldSpecError) -> list[float]:
    if (
        not isinstance(value, (list, tuple))
        or len(value) != length
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    ):
        raise error(f"{where}: expected a list of {length} numbers, got {value!r}")
    return [float(v) for v in value]


def _entries(spec: dict, key: str, allowed: set[str], error: type[InputError] = WorldSpecError) -> list[dict]:
    entries = spec.get(key, [])
    if not isinstance(entries, list):
        raise error(f"world.{key}: expected a list, got {type(entries).__name__}")
    for i, entry in enumerate(entries):
        if not isinstance(entry, dict) or "name" not in entry:
            raise error(f"world.{key}[{i}]: expected a mapping with a 'name'")
        unknown = set(entry) - allowed
        if unknown:
            raise error(
                f"world.{key}[{i}]: unknown field(s) {sorted(unknown)} in {entry['name']!r}; allowed: {sorted(allowed)}"
            )
    return entries


def check_spec(spec, error: type[InputError] = WorldSpecError) -> None:
    """Raise `error("world.<field>: <reason>")` where the section (new field names) cannot be built;
    the load of a system file checks its world so, before the schema, without building it."""
    from ..inputs.formats import check_schema

    if not isinstance(spec, dict):
        raise error(f"world: expected a mapping (arms, blocks, objects, camera), got {type(spec).__name__}")
    unknown = set(spec) - {"arms", "blocks", "objects", "camera"}
    if unknown:
        raise error(f"world: unknown field(s) {sorted(unknown)}; allowed: arms, blocks, objects, camera")
    for i, a in enumerate(_entries(spec, "arms", ARM_KEYS, error)):
        _numbers(a.get("base_m", [0, 0, 0]), 3, f"world.arms[{i}].base_m", error)
    for key in ("blocks", "objects"):
        for i, entry in enumerate(_entries(spec, key, BOX_KEYS, error)):
            where = f"world.{key}[{i}]"
            _numbers(entry.get("centre_m"), 3, f"{where}.centre_m", error)
            _numbers(entry.get("half_extents_m"), 3, f"{where}.half_extents_m", error)
            if key == "objects" and "mass_kg" not in entry:
                raise error(f"{where}: an object needs a mass (mass_kg)")
            if key == "blocks" and "mass_kg" in entry:
                raise error(f"{where}.mass_kg: a block is fixed and takes no mass (make it an object)")
    camera = spec.get("camera") or {}
    if camera:
        _numbers(camera.get("eye_m"), 3, "world.camera.eye_m", error)
        _numbers(camera.get("target_m"), 3, "world.camera.target_m", error)
    try:
        check_schema({"world": spec}, {"type": "object", "properties": {"world": WORLD_SCHEMA}}, error)
    except InputError as exc:
        raise error(str(exc)) from None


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
        check_spec(spec)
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
