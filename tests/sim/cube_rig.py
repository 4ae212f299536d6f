"""A test rig for the physical cube: the core held fixed, one layer turned by torques on its cubies.

It stands in for a gripper's fingers (which push the layer's cubies round by
friction) so that the cube's own mechanism can be tested alone. It reads the
simulation's ground truth (which cubies are in the layer), as a test may.
"""

from __future__ import annotations

import mujoco
import numpy as np

from manipla.sim import puzzle_cube as pc

QUARTER = {"": -np.pi / 2, "'": np.pi / 2, "2": -np.pi}  # clockwise seen from outside is −90° about the face axis


def fixed_cube(**options) -> tuple[mujoco.MjModel, mujoco.MjData, pc.PuzzleCube]:
    spec = mujoco.MjSpec()
    spec.option.timestep = 1e-3
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    pc.add_to(spec, pos=(0, 0, 0.5), free=False, **options)
    model = spec.compile()
    data = mujoco.MjData(model)
    cube = pc.PuzzleCube.find(model)
    settle(model, data, cube, 0.3)
    return model, data, cube


def step(model, data, cube) -> None:
    mujoco.mj_step1(model, data)
    cube.detent(model, data)
    mujoco.mj_step2(model, data)


def settle(model, data, cube, seconds: float) -> None:
    data.xfrc_applied[:] = 0
    for _ in range(round(seconds / model.opt.timestep)):
        step(model, data, cube)


def layer(data, cube, face: str) -> list[pc.Cubie]:
    axis = np.asarray(pc.AXES[face], float)
    rotations = cube.relative_rotations(data)
    return [c for c, r in zip(cube.cubies, rotations) if (r @ np.asarray(c.home)) @ axis > 0.5]


def centre_angle(model, data, face: str, members) -> float:
    """The layer's centre's turn about the face axis (rad): its hinge angle, which never wraps."""
    axis = np.asarray(pc.AXES[face], float)
    (centre,) = [c for c in members if sum(map(abs, c.home)) == 1]
    return float(data.qpos[model.jnt_qposadr[centre.joint]] * (axis @ np.asarray(centre.home)))


def turn(model, data, cube, face: str, angle: float, seconds: float = 1.0, gain: float = 0.05, members=None) -> float:
    """Turn `face`'s layer by `angle` (rad, about its outward axis) along a smooth profile under a
    PD torque shared by its cubies, then let go; returns the layer's turn achieved (rad)."""
    axis = np.asarray(pc.AXES[face], float)
    members = members or layer(data, cube, face)
    origin = centre_angle(model, data, face, members)
    start = data.time
    while data.time - start < seconds:
        s = min(1.0, (data.time - start) / (0.7 * seconds))
        goal = angle * (3 * s * s - 2 * s**3)
        tracked = centre_angle(model, data, face, members) - origin
        velocity = np.mean([data.cvel[c.body, :3] @ axis for c in members])
        torque = gain * (goal - tracked) - 0.002 * velocity
        data.xfrc_applied[:] = 0
        for cubie in members:
            data.xfrc_applied[cubie.body, 3:] = axis * torque / len(members)
        step(model, data, cube)
    settle(model, data, cube, 0.3)
    return centre_angle(model, data, face, members) - origin
