"""A Rubik plan in the viewer: the simulated cell's own MuJoCo model (arms from their MJCF files,
fingers, table, the 26-cubie puzzle cube with its stickers) posed from the plan at any time.

The arms follow the plan's joint paths (`rubik.draw.moment_at`, as the GIF
does); the fingers close over a Grasp and stay closed until the Release;
the cube's body rides with the gripper that carries it, and a turning
layer's cubies are turned by the fraction of the Turn done. Before every
step the cubies' joints are those after the turns so far, made once by
turning the physical cube's layers (`puzzle_cube.set_layer_turned`) from
the plan's scramble, so scrubbing back and forth lands on the same states.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .mjscene import MujocoScene
from .timeline import Step

VIEWS = {  # camera position, look-at (world, m)
    "cell": ((1.2, -1.7, 1.5), (0.0, -0.1, 0.7)),
    "cube on its stand": ((0.1, -0.44, 0.62), (0.0, -0.3, 0.5285)),
    "cube in the hands": ((0.12, -0.2, 1.0), (0.0, 0.0, 0.9)),
}


class RubikScene:
    """`show(t)` poses the cell at time t of the plan (`data`: the plan file's dict)."""

    title = "Rubik plan"
    views = VIEWS

    def __init__(self, server, data: dict):
        from manipla.rubik.cell import load_cell
        from manipla.rubik.draw import steps_with_states
        from manipla.rubik.execute.world import CellWorld

        if data["status"] != "success":
            raise ValueError(f"the plan's status is {data['status']}: nothing to show")
        self.plan = data
        self.cell = _where_planned(load_cell(data.get("cell_file")), data)
        self.world = CellWorld.build(self.cell, data["facelets"])
        self.model, self.data = self.world.scene.model, self.world.scene.data
        self.timeline = steps_with_states(data, self.cell)
        self._arm_qpos = [self.world.scene.arm(a.name).qpos for a in self.cell.arms]
        self.finger_qpos = [
            [int(self.model.jnt_qposadr[self.model.joint(f"{a.name}/finger{s}").id]) for s in "+-"]
            for a in self.cell.arms
        ]
        self._closed = self.cell.gripper.finger_opening  # each finger's travel to the cube's face
        free = self.model.joint("cube/free")
        self._core = int(self.model.jnt_qposadr[free.id])
        self._before = self._cube_states()
        self.view = MujocoScene(server, self.model, "/cell")
        self.steps = [_step(s, self.cell) for s, *_ in self.timeline]
        self.duration = max(s.end for s in self.steps)

    def _cube_states(self) -> list[np.ndarray]:
        """The model's qpos before each step: the cubies' joints after the turns before it."""
        from manipla.rubik.params import TurnParams
        from manipla.sim import puzzle_cube as pc

        states = []
        for step, *_ in self.timeline:
            states.append(self.data.qpos.copy())
            if isinstance(step.params, TurnParams):
                pc.set_layer_turned(
                    self.model, self.data, self.world.cube, step.params.face, step.params.quarters * np.pi / 2
                )
        self.final_qpos = self.data.qpos.copy()
        return states

    def pose(self, t: float):
        """Set the model to time t (joints, fingers, cube); returns the moment (rubik.draw.Moment)."""
        from manipla.rubik.draw import moment_at
        from manipla.rubik.params import TurnParams
        from manipla.sim import puzzle_cube as pc

        m = moment_at(self.timeline, self.cell, t)
        index = next(i for i, (s, *_) in enumerate(self.timeline) if s is m.step)
        d = self.data
        d.qpos[:] = self._before[index]
        for k in (0, 1):
            d.qpos[self._arm_qpos[k]] = m.q[k]
            d.qpos[self.finger_qpos[k]] = self._closed * _closure(m, k)
        d.qpos[self._core : self._core + 3] = m.T_body[:3, 3]
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(m.T_body[:3, :3]).ravel())
        d.qpos[self._core + 3 : self._core + 7] = quat
        mujoco.mj_kinematics(self.model, d)
        if m.face is not None and isinstance(m.step.params, TurnParams):
            pc.set_layer_turned(self.model, d, self.world.cube, m.face, m.fraction * m.step.params.quarters * np.pi / 2)
        return m

    def show(self, t: float) -> str:
        m = self.pose(t)
        self.view.update(self.data)
        joints = "\n".join(
            f"- {a.name}: " + ", ".join(f"{np.degrees(v):.1f}" for v in m.q[k]) + " °"
            for k, a in enumerate(self.cell.arms)
        )
        where = "on its stand" if m.before.place == "stand" else "in the hands"
        return f"joints\n{joints}\n\ncube {where}, orientation {m.before.orientation}"


def _where_planned(cell, data: dict):
    """The cell with its cube where the plan's Localize step expects it (`cube_position_m`), which
    need not be the cell file's stand; the cell as it is for a plan that does not say."""
    import dataclasses

    look = next((s for s in data["steps"] if s["skill"] == "Localize"), None)
    position = None if look is None else look["params"].get("cube_position_m")
    if position is None:
        return cell
    position = np.asarray(position, float)
    if position.shape != (3,) or not np.all(np.isfinite(position)):
        raise ValueError(f"the Localize step's cube_position_m must be three finite numbers, got {position.tolist()}")
    return dataclasses.replace(cell, stand=position)


def _closure(m, arm: int) -> float:
    """0 open … 1 closed on the cube: closing over a Grasp, opening over a Release."""
    s = m.step
    if s.arm == arm and s.skill == "Grasp":
        return m.fraction
    if s.arm == arm and s.skill == "Release":
        return 1.0 - m.fraction
    return 1.0 if m.before.holds[arm] is not None else 0.0


def _step(s, cell) -> Step:
    """The panel's entry of one skill step: its arm, parameters and control mode."""
    from manipla.rubik.params import GraspParams, ReachParams, TransferParams, TurnParams

    p = s.params
    lines = [f"arm: {cell.arms[s.arm].name if s.arm is not None else 'none (the camera)'}"]
    if isinstance(p, (ReachParams, GraspParams)) and p.grasp:
        g = p.grasp
        lines.append(f"grasp: face {g.face}, roll {g.roll * 90}°, {g.depth} layer(s)")
    if isinstance(p, TurnParams):
        lines.append(f"turn: face {p.face} by {p.quarters * 90:+d}° about its outward axis")
    if isinstance(p, TransferParams):
        lines.append(f"to: {p.place}, cube orientation {p.orientation}")
    c = s.control
    lines.append(f"control: {c.kind}" + (f", task frame {c.task_frame}" if c.task_frame else ""))
    axes = "\n".join(f"- {a[0]}: {a[1]} {a[2]:g}" for a in c.axes)
    if s.note:
        lines.append(f"note: {s.note}")
    details = "\n\n".join(lines) + ("\n\n" + axes if axes else "")
    move = p.move if isinstance(p, TurnParams) else None
    return Step(f"{s.skill} {move or ''}".strip(), s.start, s.end, details)
