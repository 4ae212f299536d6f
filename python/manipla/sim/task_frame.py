"""Task Frame Formalism (Mason; Bruyninckx & De Schutter) for hybrid control.

A task frame's six axes — translations x, y, z and rotations about x, y, z —
are each either *position*-controlled (a spring–damper to a target pose) or
*force*-controlled (a PI loop on the wrist sensor to a target wrench). The
axes are the task frame's; linear motion is that of the tool point and
torques are about the tool point. The law here says what each axis wants;
the driver turns that into joint torques with the arm's dynamics.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from . import checks

POSITION, FORCE = "position", "force"
AXES = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class TaskFrameCommand:
    """One hybrid order: which axes push, where the others go, how hard to push.

    ``frame``: task frame pose (4×4, world); only its axes are used.
    ``selection``: six of ``"position"``/``"force"`` for ``AXES``.
    ``target_pose``: tool pose (4×4, world) the position axes servo to.
    ``target_wrench``: [F; τ] in task-frame axes for the force axes (the
    tool's push on the environment); entries on position axes are ignored.
    """

    frame: np.ndarray
    selection: tuple[str, ...]
    target_pose: np.ndarray
    target_wrench: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "frame", checks.pose(self.frame, "task frame"))
        object.__setattr__(self, "target_pose", checks.pose(self.target_pose, "target pose"))
        object.__setattr__(self, "target_wrench", checks.vector(self.target_wrench, 6, "target wrench"))
        selection = tuple(self.selection)
        if len(selection) != 6 or any(s not in (POSITION, FORCE) for s in selection):
            raise ValueError(f"selection: expected 6 of {POSITION!r}/{FORCE!r} for axes {AXES}, got {selection}")
        object.__setattr__(self, "selection", selection)

    @property
    def force_axes(self) -> np.ndarray:
        return np.array([s == FORCE for s in self.selection])


@dataclass(frozen=True)
class HybridGains:
    """Gains per task-frame axis; defaults suit the IRp-6-like arms at 1 kHz.

    Position axes get critically damped error dynamics of ``bandwidth`` rad/s
    (the driver shapes them with the task-space inertia). Force axes keep a
    velocity damping ``force_damping`` (1/s): it bounds the approach speed
    before contact and damps the force loop once in contact.
    """

    bandwidth: np.ndarray = field(default_factory=lambda: np.full(6, 30.0))
    force_damping: float = 40.0
    force_kp: float = 0.5
    force_ki: float = 20.0
    integral_limit: float = 50.0  # anti-windup bound on the integral term (N or N·m)


def pose_error(target: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """[Δp; Δθ] in world axes taking ``pose`` to ``target`` (Δθ a rotation vector)."""
    turn = target[:3, :3] @ pose[:3, :3].T
    rotation = Rotation.from_matrix(turn, assume_valid=_surely_rotation(turn.tolist())).as_rotvec()
    return np.concatenate([target[:3, 3] - pose[:3, 3], rotation])


def _surely_rotation(m: list[list[float]]) -> bool:
    """Whether scipy's own check of a rotation matrix (determinant positive, M·Mᵀ within 1e-12 of
    the identity off the diagonal and 1e-5 on it) must pass: checked here with margins far above
    any rounding, so that `from_matrix` may skip it (three quarters of its time, at the physics
    rate) and convert the very same matrix. A doubtful matrix gets scipy's full check."""
    rows = [(r[0], r[1], r[2]) for r in m]
    for i in range(3):
        for j in range(i, 3):
            dot = rows[i][0] * rows[j][0] + rows[i][1] * rows[j][1] + rows[i][2] * rows[j][2]
            if abs(dot - (i == j)) > (1e-7 if i == j else 1e-14):
                return False
    (a, b, c), (d, e, f), (g, h, k) = rows
    return a * (e * k - f * h) - b * (d * k - f * g) + c * (d * h - e * g) > 0.5


def to_task(rot: np.ndarray, six: np.ndarray) -> np.ndarray:
    """A [linear; angular] 6-vector from world axes into the axes of ``rot`` (both halves in one
    call, which rounds as the two products would)."""
    return np.matvec(rot.T, np.reshape(six, (2, 3))).ravel()


def to_world(rot: np.ndarray, six: np.ndarray) -> np.ndarray:
    return np.matvec(rot, np.reshape(six, (2, 3))).ravel()


@dataclass
class HybridLaw:
    """The per-axis law with the force loop's integral state.

    ``step`` returns, in task-frame axes, the acceleration wanted on every
    axis (a spring–damper on position axes, pure damping on force axes) and
    the wrench to add on the force axes (target + PI on the force error).
    """

    command: TaskFrameCommand
    gains: HybridGains
    integral: np.ndarray = field(default_factory=lambda: np.zeros(6))

    def step(
        self, pose: np.ndarray, twist: np.ndarray, measured: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """``pose`` tool pose, ``twist`` its world [v; ω], ``measured`` wrench in task axes.

        Axis by axis on floats (it runs every physics step, and on six numbers a
        numpy operation costs more than the float operations it stands for,
        which round as numpy's elementwise ones do)."""
        cmd, g = self.command, self.gains
        rot = cmd.frame[:3, :3]
        error = to_task(rot, pose_error(cmd.target_pose, pose)).tolist()
        velocity = to_task(rot, twist).tolist()
        damping, limit = -g.force_damping, g.integral_limit
        accel, push, integral = [], [], []
        for axis, b, e, v, target, felt, held in zip(
            cmd.selection,
            g.bandwidth.tolist(),
            error,
            velocity,
            cmd.target_wrench.tolist(),
            np.asarray(measured).tolist(),
            self.integral.tolist(),
        ):
            force = axis == FORCE
            accel.append(damping * v if force else (b * b) * e - (2.0 * b) * v)
            force_error = target - felt if force else 0.0
            held = min(max(held + g.force_ki * force_error * dt, -limit), limit)
            integral.append(held)
            push.append(target + g.force_kp * force_error + held if force else 0.0)
        self.integral = np.array(integral)
        return np.array(accel), np.array(push)
