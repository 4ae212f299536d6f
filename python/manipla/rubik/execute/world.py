"""The Rubik cell in MuJoCo, built from the planner's own cell file.

The arms are the cell's robot files at the cell's base poses, each with a
palm that ends at the tool frame (its capsule shortened by its radius, as
the planner's collision model has it) and two actuated fingers of the
cell's gripper geometry (sim.gripper) that hold by friction; the table is a
fixed block; the cube is the physical puzzle cube (sim.puzzle_cube) of the
cell's size, free, standing on the table at the stand pose, U up, and set
to the state to be solved as a person would scramble it — by turning its
layers (here by setting the cubies' joints, before the run starts).

`read_cube` is the simulation's ground truth (facelets and alignment read
from the cubies' poses): for tests and the final report, never for the
controller.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from ...cube import Cube, solve
from ...cube.moves import invert
from ...sim import DualArmScene, EffectorDriver
from ...sim import puzzle_cube as pc
from ...sim.gripper import Fingers, Gripper, add_fingers, grip
from ...sim.scene import Box, GRIPPER_BODY, TOOL_SITE
from ..cell import Cell

CUBE = "cube"
GRIP_STROKE_PAST_FACE = 0.006  # m a finger can close beyond the cube face (what the grip can squeeze)
DETENT_PERIOD = 0.004  # s between updates of the cube's detent torques


def fingers_of(cell: Cell) -> Fingers:
    g = cell.gripper
    return Fingers(
        jaw_width=g.jaw_width,
        finger_length=g.finger_length,
        finger_radius=g.finger_radius,
        open_half_gap=cell.cube_size / 2 + g.finger_opening,
        stroke=g.finger_opening + GRIP_STROKE_PAST_FACE,
    )


@dataclass
class CellWorld:
    """The simulated cell: scene, one driver and one gripper per arm, the cube."""

    cell: Cell
    scene: DualArmScene
    drivers: tuple[EffectorDriver, EffectorDriver]
    grippers: tuple[Gripper, Gripper]
    cube: pc.PuzzleCube
    _detent_at: float = field(default=-np.inf, init=False, repr=False)  # sim time of the last detent update

    @classmethod
    def build(cls, cell: Cell, facelets: str | None = None, cube_offset=(0.0, 0.0)) -> CellWorld:
        """The cell with the cube in state `facelets`, standing `cube_offset` (m, x y) from the
        cell's stand: where a person put it down, which the controller learns only from Localize."""
        fingers = fingers_of(cell)
        offset = np.asarray(cube_offset, float)
        if offset.shape != (2,) or not np.all(np.isfinite(offset)):
            raise ValueError(f"cube offset: two finite numbers (m), got {offset.tolist()}")
        cube_at = cell.stand + np.append(offset, 0.0)

        def customise(spec: mujoco.MjSpec) -> None:
            for arm in cell.arms:
                _palm_to_tool(spec, arm.name)
                gripper = spec.body(f"{arm.name}/{GRIPPER_BODY}")
                tool = next(s for s in gripper.sites if s.name == f"{arm.name}/{TOOL_SITE}")
                add_fingers(spec, gripper, f"{arm.name}/", tool_pos=tool.pos, tool_quat=tool.quat, fingers=fingers)
            pc.add_to(spec, CUBE, pos=cube_at, edge=cell.cube_size)
            for arm in cell.arms:
                grip(spec, f"{arm.name}/", pc.cubie_geoms(CUBE), fingers)

        table = Box("table", cell.table_half, _translation(cell.table_centre))
        eye = cell.camera[:3, 3]
        scene = DualArmScene.build(
            [(_robot_name(cell, i), arm.base, arm.name) for i, arm in enumerate(cell.arms)],
            blocks=[table],
            camera_eye=eye,
            camera_target=eye + cell.camera[:3, 2],
            customise=customise,
        )
        for arm in cell.arms:
            scene.set_joints(arm.name, arm.home)
        first, second = cell.arms
        drivers = (EffectorDriver(scene, first.name), EffectorDriver(scene, second.name))
        grippers = (Gripper(scene.model, f"{first.name}/", fingers), Gripper(scene.model, f"{second.name}/", fingers))
        for gripper in grippers:
            gripper.open(scene.data)
        cube = pc.PuzzleCube.find(scene.model, CUBE)
        world = cls(cell, scene, drivers, grippers, cube)
        if facelets is not None:
            world.scramble_to(facelets)
        return world

    def scramble_to(self, facelets: str) -> None:
        """Set the cube to `facelets` (as seen U up on the stand) by turning its layers."""
        target = Cube.from_facelets(facelets)
        solution = solve(target, max_length=22)
        if solution.moves is None:  # every state has one of 20 moves or fewer
            raise ValueError(f"no way to scramble the cube to {facelets} found")
        moves = invert(solution.moves)
        model, data = self.scene.model, self.scene.data
        for move in moves:
            pc.set_layer_turned(model, data, self.cube, move.face, {1: -1, 3: 1, 2: 2}[move.power] * np.pi / 2)
        mujoco.mj_forward(model, data)
        reading = self.read_cube()
        if reading.facelets != target.facelets:
            raise RuntimeError(f"the simulated cube reads {reading.facelets} after the scramble, not {target.facelets}")

    def read_cube(self) -> pc.CubeReading:
        """Ground truth: the cube's state and alignment from its cubies' poses."""
        return pc.read_state(self.scene.model, self.scene.data, self.cube)

    def cube_pose(self) -> np.ndarray:
        """Ground truth: the core's pose (world)."""
        pose = np.eye(4)
        pose[:3, :3] = self.scene.data.xmat[self.cube.core].reshape(3, 3)
        pose[:3, 3] = self.scene.data.xpos[self.cube.core]
        return pose

    def step(self, dt: float) -> None:
        """Advance `dt` s (whole physics steps); the cube's detent torques are set whenever
        DETENT_PERIOD has passed and held in between (a 6 rad/s spring on a cubie, so a 4 ms hold
        changes nothing, and they cost as much as one arm's servo and sensors together)."""
        model, data, timestep = self.scene.model, self.scene.data, self.scene.timestep
        steps = round(dt / timestep)
        if steps < 1 or abs(steps * timestep - dt) > 1e-9:
            raise ValueError(f"dt={dt} is not a multiple of the timestep {timestep}")
        while steps > 0:
            if data.time - self._detent_at >= DETENT_PERIOD - timestep / 2:
                self.cube.detent(model, data)
                self._detent_at = data.time
            chunk = min(steps, max(1, round((self._detent_at + DETENT_PERIOD - data.time) / timestep)))
            self.scene.advance(chunk)
            steps -= chunk


def _translation(xyz) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = xyz
    return pose


def _robot_name(cell: Cell, index: int) -> str:
    """The cell's robot entry: a shipped model's name or an MJCF file's path (the planner's file)."""
    robot = cell.source["arms"][index]["robot"]
    if robot.endswith((".urdf", ".URDF")):
        raise ValueError(f"arms/{index}: the simulation builds arms from MJCF; {robot} is URDF")
    return robot


def _palm_to_tool(spec: mujoco.MjSpec, arm: str) -> None:
    """End the palm's capsule at the tool frame (shortened by its radius), as the planner's
    collision model does: otherwise its round cap would reach into the cube it grips."""
    gripper = spec.body(f"{arm}/{GRIPPER_BODY}")
    tool = next(s for s in gripper.sites if s.name == f"{arm}/{TOOL_SITE}").pos
    for geom in gripper.geoms:
        if geom.type == mujoco.mjtGeom.mjGEOM_CAPSULE and np.allclose(geom.fromto[3:], tool):
            a, b, radius = np.asarray(geom.fromto[:3]), np.asarray(geom.fromto[3:]), geom.size[0]
            geom.fromto = np.concatenate([a, b - radius * (b - a) / np.linalg.norm(b - a)])
