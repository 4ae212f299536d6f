"""Effector driver (the EDP's kernel) for one simulated arm.

Two modes, switched by the order last given:

* **position** — computed torque: ``τ = M(q)(q̈ᵣ + Kd ėq + Kp eq) + c(q, q̇)``
  with MuJoCo's mass matrix and bias forces (gravity, Coriolis) evaluated
  every physics step. Chosen over the MJCF's ``<position>`` servos because
  those have no damping and no gravity compensation: following a 2 s quintic
  on irp6_6dof they err by up to 0.23 rad and still by 0.21 rad 1 s after it
  ends (oscillation and sag), whereas this law decouples the joints, gives
  each the same critically damped error dynamics of ``bandwidth`` rad/s and
  tracks the same move within 3e-5 rad.
* **task** — hybrid position/force control in a task frame
  (:mod:`manipla.sim.task_frame`), operational-space style: the per-axis
  accelerations shaped by the task-space inertia, plus the force axes' push,
  through the Jacobian transpose, plus gravity/Coriolis compensation.

Orders are set-points; the servo runs at the physics rate inside
``DualArmScene.step``. Between orders the joint reference is extrapolated
with the ordered velocity and acceleration, so an ECP running at a slower
period still yields a smooth reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from . import checks
from .scene import DualArmScene
from .sensors import WristSensor
from .task_frame import HybridGains, HybridLaw, TaskFrameCommand, to_task, to_world

POSITION_MODE, TASK_MODE = "position", "task"


@dataclass(frozen=True)
class ArmState:
    """What the EDP publishes: joint state, tool pose (world) and wrist wrench."""

    time: float
    mode: str
    q: np.ndarray
    qd: np.ndarray
    tool_pose: np.ndarray
    wrench: np.ndarray  # [F; τ] the tool exerts, tool-frame axes (see sensors)


@dataclass(frozen=True)
class _ServoTerms:
    """A joint order (q, q̇, q̈ at `time`; the reference qᵣ = q + q̇τ + q̈τ²/2 after τ s) in the
    form the servo needs: the law's commanded acceleration q̈ᵣ + Kd(q̇ᵣ − q̇) + Kp(qᵣ − q) is
    c0 + τ(c1 + τ c2) − Kd q̇ − Kp q, with c0, c1, c2 computed once per order. The servo runs at
    the physics rate on five or six joints, where a numpy operation costs more than the loop of
    float operations it stands for (which round exactly as numpy's elementwise ones do), so the
    terms are lists of floats."""

    time: float
    c0: list[float]
    c1: list[float]
    c2: list[float]

    @classmethod
    def of(cls, time: float, q: list[float], qd: list[float], qdd: list[float], kp: float, kd: float) -> _ServoTerms:
        half_kp = 0.5 * kp
        rows = list(zip(q, qd, qdd))
        return cls(
            time,
            [a + kd * v + kp * p for p, v, a in rows],
            [kd * a + kp * v for _, v, a in rows],
            [half_kp * a for _, _, a in rows],
        )

    def acceleration(self, t: float, q: list[float], qd: list[float], kp: float, kd: float) -> list[float]:
        tau = t - self.time
        return [
            c0 + tau * (c1 + tau * c2) - kd * v - kp * p for c0, c1, c2, v, p in zip(self.c0, self.c1, self.c2, qd, q)
        ]


def _as_slice(indices: np.ndarray) -> slice | np.ndarray:
    """A run of consecutive indices as a slice (a view, several times cheaper than fancy indexing)."""
    first = int(indices[0])
    consecutive = np.array_equal(indices, np.arange(first, first + len(indices)))
    return slice(first, first + len(indices)) if consecutive else indices


_IDENTITY = np.eye(4)


def tool_pose(data: mujoco.MjData, site: int) -> np.ndarray:
    pose = _IDENTITY.copy()
    pose[:3, :3] = data.site_xmat[site].reshape(3, 3)
    pose[:3, 3] = data.site_xpos[site]
    return pose


class EffectorDriver:
    """Drives one arm of a scene; registers its servo with the scene."""

    def __init__(self, scene: DualArmScene, arm: str, bandwidth: float = 40.0, gains: HybridGains | None = None):
        self.scene = scene
        self.arm = scene.arm(arm)
        self.kp = checks.positive(bandwidth, "bandwidth") ** 2
        self.kd = 2.0 * bandwidth  # critical damping
        self.gains = gains or HybridGains()
        model = scene.model
        self._range = (model.jnt_range[self._joint_ids(), 0].tolist(), model.jnt_range[self._joint_ids(), 1].tolist())
        self._accel = np.zeros(model.nv)
        self._mass_accel = np.zeros(model.nv)
        self._qpos, self._dofs, self._actuators = (
            _as_slice(self.arm.qpos),
            _as_slice(self.arm.dof),
            _as_slice(self.arm.actuators),
        )
        self._jac = np.zeros((6, model.nv))
        self.sensor = WristSensor(model, self.arm)
        self._law: HybridLaw | None = None  # the task-frame order; None under position control
        self.hold()
        scene.add_servo(self._servo)

    def _joint_ids(self) -> np.ndarray:
        return np.array([self.scene.model.dof_jntid[d] for d in self.arm.dof])

    @property
    def mode(self) -> str:
        return POSITION_MODE if self._law is None else TASK_MODE

    def move_joints(self, q, qd=None, qdd=None) -> None:
        """Position order: reach ``q`` (with feed-forward ``qd``, ``qdd`` if given)."""
        n, name = self.arm.nq, self.arm.name
        q = checks.floats(q, n, f"{name} joint target")
        bad = [
            joint
            for joint, v, low, high in zip(self.arm.joint_names, q, self._range[0], self._range[1])
            if v < low or v > high
        ]
        if bad:
            raise ValueError(f"{name} joint target outside the joint range for {bad}")
        qd = [0.0] * n if qd is None else checks.floats(qd, n, f"{name} joint velocity")
        qdd = [0.0] * n if qdd is None else checks.floats(qdd, n, f"{name} joint acceleration")
        self._set_order(q, qd, qdd)

    def hold(self) -> None:
        """Position order: stay where the arm is now (the safe state)."""
        n = self.arm.nq
        self._set_order(self.scene.data.qpos[self._qpos].tolist(), [0.0] * n, [0.0] * n)

    def _set_order(self, q: list[float], qd: list[float], qdd: list[float]) -> None:
        self._terms = _ServoTerms.of(self.scene.time, q, qd, qdd, self.kp, self.kd)
        self._law = None

    def task(self, command: TaskFrameCommand) -> None:
        """Position–force order in a task frame; the force integral starts at zero."""
        if not isinstance(command, TaskFrameCommand):
            raise ValueError(f"expected a TaskFrameCommand, got {type(command).__name__}")
        self._law = HybridLaw(command, self.gains)

    def joints(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, q̇) only: what an EDP publishes every period, without the pose and wrench."""
        data = self.scene.data
        return data.qpos[self._qpos].copy(), data.qvel[self._dofs].copy()

    def state(self) -> ArmState:
        data = self.scene.data
        return ArmState(
            time=float(data.time),
            mode=self.mode,
            q=data.qpos[self._qpos].copy(),
            qd=data.qvel[self._dofs].copy(),
            tool_pose=tool_pose(data, self.arm.tool_site),
            wrench=self.sensor.read(data),
        )

    def wrench(self) -> np.ndarray:
        """The wrist wrench alone ([F; τ], tool frame; see sensors): what an EDP publishes every
        period besides the joints, without building the tool pose."""
        return self.sensor.read(self.scene.data)

    def _servo(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        law = self._law
        torque = self._joint_torque(model, data) if law is None else self._task_torque(model, data, law)
        if type(self._actuators) is slice:  # a view: the sum goes straight into ctrl
            np.add(torque, data.qfrc_bias[self._dofs], out=data.ctrl[self._actuators])
        else:
            data.ctrl[self._actuators] = torque + data.qfrc_bias[self._dofs]

    def _joint_torque(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        dof = self._dofs
        self._accel[dof] = self._terms.acceleration(
            data.time, data.qpos[self._qpos].tolist(), data.qvel[dof].tolist(), self.kp, self.kd
        )
        # The arm's rows of M couple only its own dofs, so M·a over the full
        # state (zero outside the arm) restricted to them is the arm's inertial torque.
        mujoco.mj_mulM(model, data, self._mass_accel, self._accel)
        return self._mass_accel[dof]

    def _task_torque(self, model: mujoco.MjModel, data: mujoco.MjData, law: HybridLaw) -> np.ndarray:
        """Operational-space hybrid control: τ = Jᵀ R (Λ_T a_T + f_T).

        Λ, the task-space inertia, makes the commanded accelerations come out
        as ordered on every axis whatever the arm's posture, so one set of
        gains is stable for the heavy shoulder and the light wrist alike. On
        the 5-DOF arm Λ is a pseudo-inverse: the one direction it cannot move
        in gets no command.
        """
        arm, dof = self.arm, self.arm.dof
        mujoco.mj_jacSite(model, data, self._jac[:3], self._jac[3:], arm.tool_site)
        jac = self._jac[:, dof]
        rot = law.command.frame[:3, :3]
        pose = tool_pose(data, arm.tool_site)
        tool_wrench = self.sensor.read(data)
        measured = to_task(rot, to_world(pose[:3, :3], tool_wrench))
        accel, push = law.step(pose, jac @ data.qvel[dof], measured, model.opt.timestep)
        inertia = self._task_inertia(model, data, jac)
        return jac.T @ (inertia @ to_world(rot, accel) + to_world(rot, push))

    def _task_inertia(self, model: mujoco.MjModel, data: mujoco.MjData, jac: np.ndarray) -> np.ndarray:
        """Λ = (J M⁻¹ Jᵀ)⁺ in world axes, from the arm's block of M."""
        full = np.zeros((6, model.nv))
        full[:, self.arm.dof] = jac
        solved = np.zeros_like(full)
        mujoco.mj_solveM(model, data, solved, full)
        return _pinv_symmetric(full @ solved.T, 1e-8)


def _pinv_symmetric(a: np.ndarray, rcond: float) -> np.ndarray:
    """``np.linalg.pinv(a, rcond, hermitian=True)`` for one real symmetric matrix, step for step
    (the same eigendecomposition, ordering and products, so the same bits) without the general
    function's checks and dispatch, which cost three times the decomposition at the physics rate."""
    s, u = np.linalg.eigh(a.conjugate())
    sign = np.copysign(1.0, s)
    s = abs(s)
    order = np.argsort(s)[::-1]
    sign, s = sign[order], s[order]
    u = np.take_along_axis(u, order[None, :], axis=-1)
    vt = np.transpose(u * sign[None, :]).conjugate()
    large = s > rcond * s.max()
    s = np.divide(1, s, where=large, out=s)
    s[~large] = 0
    return np.matmul(np.transpose(vt), np.multiply(s[:, None], np.transpose(u)))
