"""A MuJoCo scene built from the project's own MJCF arms.

The arms are the files the planners load (``manipla/robots/models``), attached
with ``mujoco.MjSpec`` at their base poses, so the simulated kinematics are
the planned ones. Building adds what a work cell needs and the robot files
leave out: a floor, fixed blocks, free objects, a wrist force/torque sensor
pair per arm, one pre-declared (inactive) weld per gripper–object pair for
grasping, and an offscreen camera. The arms' ``<position>`` actuators become
torque motors: the effector driver (:mod:`manipla.sim.edp`) closes the servo
loop itself, which is what an EDP does on real hardware.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from ..robots.model import MODELS_DIR
from . import checks

GRIPPER_BODY = "gripper"
TOOL_SITE = "tool"
FT_SITE = "wrist_ft"
CAMERA = "overview"

Servo = Callable[[mujoco.MjModel, mujoco.MjData], None]


@dataclass(frozen=True)
class Box:
    """A box: ``half_size`` (m) at ``pose`` (4×4, world). ``mass`` None = fixed block."""

    name: str
    half_size: Sequence[float] | np.ndarray
    pose: np.ndarray
    mass: float | None = None
    rgba: Sequence[float] = (0.6, 0.6, 0.7, 1.0)


@dataclass(frozen=True)
class Arm:
    """Where one arm lives in the compiled model (all indices are MuJoCo's)."""

    name: str
    robot: str
    base: np.ndarray
    joint_names: list[str]
    qpos: np.ndarray
    dof: np.ndarray
    actuators: np.ndarray
    gripper: int
    tool_site: int
    ft_site: int
    force_adr: int
    torque_adr: int

    @property
    def nq(self) -> int:
        return len(self.qpos)


def _quat(rot: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rot).ravel())
    return quat


def _robot_spec(robot: str) -> mujoco.MjSpec:
    """The arm (a shipped model's name, or an MJCF file's path) with its F/T sensor pair and
    torque motors."""
    path = Path(robot) if robot.endswith(".xml") else MODELS_DIR / f"{robot}.xml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in MODELS_DIR.glob("*.xml")))
        raise ValueError(f"unknown robot {robot!r}; known: {known}")
    spec = mujoco.MjSpec.from_file(str(path))
    # The sensor site sits at the wrist centre (gripper origin) in the gripper's
    # axes, which are the tool's axes: the sensor measures everything the
    # gripper transmits to the wrist.
    spec.body(GRIPPER_BODY).add_site(name=FT_SITE, pos=[0, 0, 0], size=[0.01])
    for kind, suffix in ((mujoco.mjtSensor.mjSENS_FORCE, "force"), (mujoco.mjtSensor.mjSENS_TORQUE, "torque")):
        spec.add_sensor(name=f"wrist_{suffix}", type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=FT_SITE)
    for actuator in spec.actuators:
        actuator.set_to_motor()
    _exclude_adjacent_links(spec)
    return spec


def _exclude_adjacent_links(spec: mujoco.MjSpec) -> None:
    """Exclude contacts between consecutive links with geometry.

    MuJoCo only filters parent–child pairs; the wrist bodies carry no geometry,
    so the forearm and gripper capsules (which meet at the wrist centre by
    design) would otherwise touch permanently.
    """
    for body in spec.bodies:
        if not body.geoms:
            continue
        link = body.parent
        while link is not None and link.name != "world" and not link.geoms:
            link = link.parent
        if link is not None and link.name not in ("world", body.parent.name):
            spec.add_exclude(bodyname1=link.name, bodyname2=body.name)


def _add_box(spec: mujoco.MjSpec, box: Box) -> None:
    pose = checks.pose(box.pose, f"pose of {box.name!r}")
    half = checks.vector(box.half_size, 3, f"half_size of {box.name!r}")
    body = spec.worldbody.add_body(name=box.name, pos=pose[:3, 3], quat=_quat(pose[:3, :3]))
    if box.mass is not None:
        body.add_freejoint()
        mass = checks.positive(box.mass, f"mass of {box.name!r}")
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=half, mass=mass, rgba=box.rgba)
    else:
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=half, rgba=box.rgba)


def _add_camera(spec: mujoco.MjSpec, eye: np.ndarray, target: np.ndarray) -> None:
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    if np.linalg.norm(right) < 1e-6:  # looking straight down or up: the image's up is world +y
        right = np.cross(forward, [0.0, 1.0, 0.0]) * -np.sign(forward[2])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    # A MuJoCo camera looks along its -z axis, with +y up in the image.
    spec.worldbody.add_camera(name=CAMERA, pos=eye, xyaxes=np.concatenate([right, up]))


def _arm_entries(arms) -> list[tuple[str, np.ndarray, str]]:
    """(robot, base pose, name) of each arm."""
    entries: list[tuple[str, np.ndarray, str]] = []
    for i, entry in enumerate(arms):
        if len(entry) not in (2, 3):
            raise ValueError(f"arm {i}: expected (robot, base_pose) or (robot, base_pose, name)")
        robot, base = entry[0], checks.pose(entry[1], f"base pose of arm {i}")
        name = entry[2] if len(entry) == 3 else f"arm{i}"
        entries.append((robot, base, name))
    names = [name for _, _, name in entries]
    if len(set(names)) != len(names):
        raise ValueError(f"arm names must be unique, got {names}")
    return entries


@dataclass
class DualArmScene:
    """The compiled model and data, plus per-arm index maps.

    Drivers register a *servo* (``add_servo``); ``step(dt)`` runs every servo
    before each physics step, so torque loops run at the physics rate (1 kHz by
    default) whatever period the caller steps at, as an EDP's servo loop does.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    arms: dict[str, Arm]
    objects: list[str]
    blocks: list[str]
    _servos: list[Servo] = field(default_factory=list)
    _option: mujoco.MjOption = field(init=False, repr=False)  # the model's options, looked up once (a live view)

    def __post_init__(self):
        self._option = self.model.opt

    @classmethod
    def build(
        cls,
        arms,
        objects: Sequence[Box] = (),
        blocks: Sequence[Box] = (),
        timestep: float = 1e-3,
        camera_eye: Sequence[float] | np.ndarray = (3.0, -3.0, 2.5),
        camera_target: Sequence[float] | np.ndarray = (0.0, 0.0, 0.6),
        customise: Callable[[mujoco.MjSpec], None] | None = None,
    ) -> DualArmScene:
        """Compile a scene: ``arms`` is a list of ``(robot, base_pose[, name])``; ``customise``
        adds what a task needs (fingers, a puzzle cube) to the spec before it compiles."""
        entries = _arm_entries(arms)
        if not entries:
            raise ValueError("a scene needs at least one arm")
        spec = mujoco.MjSpec()
        spec.option.timestep = checks.positive(timestep, "timestep")
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.visual.global_.offwidth, spec.visual.global_.offheight = 640, 480
        spec.worldbody.add_light(pos=[0, 0, 4], dir=[0, 0, -1], diffuse=[0.8, 0.8, 0.8])
        spec.worldbody.add_geom(
            name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1], rgba=[0.3, 0.35, 0.3, 1]
        )
        joints = {}
        for robot, base, name in entries:
            frame = spec.worldbody.add_frame(pos=base[:3, 3], quat=_quat(base[:3, :3]))
            robot_spec = _robot_spec(robot)
            joints[name] = [j.name for j in robot_spec.joints]  # the arm's own, not what customise adds
            spec.attach(robot_spec, prefix=f"{name}/", frame=frame)
        boxes = [*objects, *blocks]
        for box in objects:
            if box.mass is None:
                raise ValueError(f"object {box.name!r} needs a mass (a block has none)")
        for box in blocks:
            if box.mass is not None:
                raise ValueError(f"block {box.name!r} is fixed and takes no mass")
        for box in boxes:
            _add_box(spec, box)
        for _, _, arm in entries:
            for box in objects:
                _add_grasp(spec, arm, box.name)
        _add_camera(spec, np.asarray(camera_eye, float), np.asarray(camera_target, float))
        if customise is not None:
            customise(spec)
        try:
            model = spec.compile()
        except ValueError as exc:  # MuJoCo reports name clashes and the like this way
            raise ValueError(f"scene does not compile: {exc}") from exc
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        arm_maps = {name: _arm_map(model, robot, base, name, joints[name]) for robot, base, name in entries}
        return cls(model, data, arm_maps, [b.name for b in objects], [b.name for b in blocks])

    @property
    def timestep(self) -> float:
        return float(self._option.timestep)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def arm(self, name: str) -> Arm:
        if name not in self.arms:
            raise ValueError(f"no arm {name!r}; arms: {', '.join(self.arms)}")
        return self.arms[name]

    def set_joints(self, arm: str, q) -> None:
        """Place an arm at ``q`` at rest (a reset, not a motion)."""
        info = self.arm(arm)
        self.data.qpos[info.qpos] = checks.vector(q, info.nq, f"{arm} joint positions")
        self.data.qvel[info.dof] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def add_servo(self, servo: Servo) -> None:
        self._servos.append(servo)

    def remove_servo(self, servo: Servo) -> None:
        """Stop calling `servo` (one added for a while: a run's observer on a world that outlives it)."""
        self._servos.remove(servo)

    def step(self, dt: float) -> None:
        """Advance ``dt`` seconds (a whole number of physics steps)."""
        steps = round(checks.positive(dt, "dt") / self.timestep)
        if steps < 1 or abs(steps * self.timestep - dt) > 1e-9:
            raise ValueError(f"dt={dt} is not a multiple of the timestep {self.timestep}")
        self.advance(steps)

    def advance(self, steps: int) -> None:
        """Advance `steps` physics steps (`step` without its check of dt, for a loop that has
        checked it once)."""
        model, data, servos = self.model, self.data, self._servos
        for _ in range(steps):
            # step1 brings kinematics, mass matrix and bias forces up to date with
            # qpos/qvel, so the servos compute torques on the current state.
            mujoco.mj_step1(model, data)
            for servo in servos:
                servo(model, data)
            mujoco.mj_step2(model, data)


def grasp_name(arm: str, obj: str) -> str:
    return f"grasp:{arm}:{obj}"


def _add_grasp(spec: mujoco.MjSpec, arm: str, obj: str) -> None:
    """An inactive weld gripper→object; the gripper has no fingers, the weld
    stands in for them, so gripper–object contacts are excluded (they would
    fight the weld)."""
    gripper = f"{arm}/{GRIPPER_BODY}"
    spec.add_equality(
        name=grasp_name(arm, obj),
        type=mujoco.mjtEq.mjEQ_WELD,
        objtype=mujoco.mjtObj.mjOBJ_BODY,
        name1=gripper,
        name2=obj,
        active=False,
    )
    spec.add_exclude(bodyname1=gripper, bodyname2=obj)


def _arm_map(model: mujoco.MjModel, robot: str, base: np.ndarray, name: str, joint_names: list[str]) -> Arm:
    prefix = f"{name}/"
    joints = [model.joint(prefix + j).id for j in joint_names]
    actuators = [model.actuator_trnid[a, 0] for a in range(model.nu)]
    by_joint = {int(j): a for a, j in enumerate(actuators)}
    force = model.sensor(f"{prefix}wrist_force").id
    torque = model.sensor(f"{prefix}wrist_torque").id
    return Arm(
        name=name,
        robot=robot,
        base=base,
        joint_names=[model.joint(j).name[len(prefix) :] for j in joints],
        qpos=np.array([model.jnt_qposadr[j] for j in joints]),
        dof=np.array([model.jnt_dofadr[j] for j in joints]),
        actuators=np.array([by_joint[j] for j in joints]),
        gripper=model.body(prefix + GRIPPER_BODY).id,
        tool_site=model.site(prefix + TOOL_SITE).id,
        ft_site=model.site(prefix + FT_SITE).id,
        force_adr=int(model.sensor_adr[force]),
        torque_adr=int(model.sensor_adr[torque]),
    )
