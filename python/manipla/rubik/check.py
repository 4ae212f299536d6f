"""Re-check a Rubik plan from its file alone, in four layers, each reported as its own.

- **symbolic**: the steps replayed on the domain's state (``domain.SKILLS``, the planner's own skill
  rules: who holds what and how deep, where the cube is, its orientation and facelets); every
  precondition must hold and the replayed cube end solved. It checks the labels' bookkeeping only.
- **timing** (``timing.py``): from the plan's own start/duration times, its joint paths and the robot
  files' velocity and acceleration limits: least motion and turn durations, both hands present (grasp
  closed, partner compliant) through every turn, no arm moving while it holds during a turn, no two
  steps of one arm at once.
- **geometry** (``stickers.py``): a sticker model of the cube driven by the joint paths alone, with
  MuJoCo forward kinematics on the arms' own robot files (not the planner's Pinocchio model): grips from
  where the fingers are, layers turning with the gripper that rolls, the cube following the arm that
  holds it alone. ``solved`` comes from here: each face one colour, the cube back at the stand.
- **dense** (optional, slow): each joint path sampled densely (max joint step `resolution`); at every
  sample Pinocchio forward kinematics and coal (GJK/EPA) distances between the moving arm's capsules and
  fingers, the other arm, the table and the cube — which stands still, or is carried by the arm that
  holds it alone, or, during a turn, keeps its pose relative to the arm holding its two layers. Also:
  joint limits, continuity, that a turn moves only the wrist roll about an axis through the cube's
  centre and keeps the closed chain closed (manipla.chain's mechanism, the layer a passive joint), that
  the geometry agrees with the symbolic state after each grasp, turn and transfer, and that every grasp
  puts the gripper at its grasp frame on the cube. It shares Pinocchio with the planner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import coal
import numpy as np

from manipla.cube import Cube
from manipla.robots import Workspaces
from manipla.robots.transforms import inverse, pose
from manipla.skills import PlanViolation, replay

from .cell import Cell
from .domain import SKILLS, CubeWorld
from .grasps import Grasp, grasp_frame
from .orientation import NORMALS, ROTATIONS
from .planfile import plan_cell, skills_from_dict
from .stickers import arm_kinematics, replay_geometry
from .timing import check_timing

_KINEMATICS = Workspaces()  # the checker's own kinematics workspaces (it shares none with the planner)
CLOSURE_TOL = 1e-8  # the plan file keeps joint values to 1e-12 rad


LAYERS = ("symbolic", "timing", "geometry", "dense")


@dataclass(frozen=True)
class Violation:
    layer: str  # one of LAYERS: which check found it
    step: int | None  # the step's index in the plan (None: the plan as a whole, e.g. its end)
    skill: str | None
    reason: str

    def __str__(self) -> str:
        where = f"step {self.step} ({self.skill})" if self.step is not None else "end"
        return f"{self.layer}: {where}: {self.reason}"

    def to_dict(self) -> dict:
        return {"layer": self.layer, "step": self.step, "skill": self.skill, "reason": self.reason}


@dataclass
class CheckReport:
    findings: list[Violation] = field(default_factory=list)
    layers: dict = field(default_factory=dict)  # layer → "passed", "failed" or "skipped (why)"
    notes: list[str] = field(default_factory=list)
    min_clearance: float = np.inf
    max_limit_excess: float = 0.0
    samples: int = 0
    solved: bool = False  # from the geometry replay
    symbolic_solved: bool = False  # from the symbolic replay (the labels)
    max_turn_closure: float = 0.0

    @property
    def violations(self) -> list[str]:
        return [str(v) for v in self.findings]

    @property
    def ok(self) -> bool:
        return not self.findings and self.solved

    def add(self, layer: str, step: int | None, skill: str | None, reason: str) -> None:
        self.findings.append(Violation(layer, step, skill, reason))

    def of(self, layer: str) -> list[Violation]:
        return [v for v in self.findings if v.layer == layer]

    def to_dict(self) -> dict:
        return {
            "ok": self.ok,
            "solved": self.solved,
            "symbolic_solved": self.symbolic_solved,
            "layers": self.layers,
            "violations": self.violations,
            "findings": [v.to_dict() for v in self.findings],
            "notes": self.notes,
            "min_clearance": self.min_clearance if np.isfinite(self.min_clearance) else None,
            "max_limit_excess": self.max_limit_excess,
            "samples": self.samples,
            "max_turn_closure": self.max_turn_closure,
        }


class _Geometry:
    """coal shapes of the cell, posed by Pinocchio forward kinematics."""

    def __init__(self, cell: Cell):
        self.cell = cell
        self.req = coal.DistanceRequest()
        half = cell.cube_size / 2
        self.cube = coal.Box(*([2 * half] * 3))
        self.table = coal.Box(*(2 * cell.table_half))
        self.table_tf = _tf(pose(cell.table_centre))

    def arm_parts(self, arm_index: int, q) -> list[tuple[coal.CollisionGeometry, coal.Transform3s, bool]]:
        """(shape, placement, is_gripper) of each link capsule and finger."""
        arm = self.cell.arms[arm_index]
        robot = arm.robot
        kin = _KINEMATICS.of(robot)
        T_tool = arm.base @ kin.tool_pose(q)
        parts: list[tuple[coal.CollisionGeometry, coal.Transform3s, bool]] = []
        for c in robot.capsules:
            T = arm.base @ kin.frame(robot.frame_id(c.body))
            a, b = T[:3, :3] @ c.a + T[:3, 3], T[:3, :3] @ c.b + T[:3, 3]
            palm = bool(np.linalg.norm(b - T_tool[:3, 3]) < 1e-9)
            if palm:
                b = b - c.radius * (b - a) / np.linalg.norm(b - a)
            parts.append((*_capsule(a, b, c.radius), palm))
        g = self.cell.gripper
        offset = self.cell.cube_size / 2 + g.finger_radius + g.finger_opening
        z = T_tool[:3, 2]
        for side in (1, -1):
            base = T_tool[:3, 3] + side * offset * T_tool[:3, 0]
            parts.append(
                (
                    *_capsule(
                        base + g.finger_radius * z, base + (g.finger_length - g.finger_radius) * z, g.finger_radius
                    ),
                    True,
                )
            )
        return parts

    def distance(self, a, ta, b, tb) -> float:
        return float(coal.distance(a, ta, b, tb, self.req, coal.DistanceResult()))


def _tf(T: np.ndarray) -> coal.Transform3s:
    tf = coal.Transform3s()
    tf.setRotation(T[:3, :3])
    tf.setTranslation(T[:3, 3])
    return tf


def _capsule(a, b, radius) -> tuple[coal.CollisionGeometry, coal.Transform3s]:
    """A coal capsule from a to b (coal's capsules lie along their frame's z)."""
    axis = b - a
    length = math.sqrt(axis @ axis)
    z = axis / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
    x = _cross(z, np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0]))
    x /= math.sqrt(x @ x)
    tf = coal.Transform3s()
    tf.setRotation(np.array([x, _cross(z, x), z]).T)
    tf.setTranslation((a + b) / 2)
    return coal.Capsule(radius, length), tf


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """u × v of two 3-vectors (np.cross's general broadcasting costs ten times more here)."""
    return np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]])


def check_plan(data: dict, cell: Cell, resolution: float = 0.02, dense: bool = True, progress=None) -> CheckReport:
    """Every violation found in the plan by each layer (none: it is valid), with the cube on the stand
    where the plan's Localize step expects it. `dense=False` leaves out the slow dense layer;
    `progress(done, total)` is called after each step the dense layer has checked."""
    report = CheckReport()
    cell = plan_cell(data, cell)
    steps = data["steps"]

    def skill_of(i):
        return None if i is None else steps[i]["skill"]

    skills = skills_from_dict(data)
    world = CubeWorld(
        Cube.from_facelets(data["facelets"]).facelets,
        cube_size=cell.cube_size,
        jaw_width=cell.gripper.jaw_width,
        solo_hold_layers=cell.gripper.solo_hold_layers,
    )
    states = []
    try:
        for step in skills.steps:
            world = replay([step], SKILLS, world)
            states.append(world)
    except PlanViolation as exc:
        report.add("symbolic", len(states), exc.skill, exc.reason)
    else:
        report.symbolic_solved = world.cube.is_solved
        if not report.symbolic_solved:
            report.add("symbolic", None, None, "the replayed plan leaves the cube unsolved")

    try:
        arms = arm_kinematics(cell)
    except (ValueError, OSError) as exc:
        arms = None
        report.add("timing", None, None, f"no robot limits to judge by: {exc}")
    if arms is not None:
        found, notes = check_timing(steps, arms)
        for i, reason in found:
            report.add("timing", i, skill_of(i), reason)
        report.notes += [f"timing: {n}" for n in notes]

    geometry = replay_geometry(data, cell, cell.stand, arms)
    for i, reason in geometry.findings:
        report.add("geometry", i, skill_of(i), reason)
    if geometry.stopped_at is not None:
        report.notes.append(f"geometry: the replay stopped at step {geometry.stopped_at} (the cube torn or dropped)")
    report.solved = geometry.solved

    if dense:
        _check_geometry(skills.steps[: len(states)], states, cell, resolution, report, progress)
        if len(states) < len(skills.steps):
            report.notes.append(f"dense: checked up to step {len(states) - 1}, where the symbolic replay stopped")
    for layer in LAYERS:
        if layer == "dense" and not dense:
            report.layers[layer] = "skipped (not asked for)"
        else:
            report.layers[layer] = "failed" if report.of(layer) else "passed"
    return report


def _check_geometry(steps, states, cell: Cell, resolution: float, report: CheckReport, progress=None) -> None:
    """Paths against the world; after every step that moves or grips the cube,
    the geometry must agree with the symbolic state (place, orientation, grasps)."""
    geo = _Geometry(cell)
    q = [arm.home.copy() for arm in cell.arms]
    T_cube = pose(cell.stand)
    holds: list = [None, None]
    for i, (step, world) in enumerate(zip(steps, states)):
        if step.skill == "Release":
            holds[step.arm] = None
        if step.path is not None:
            T_cube = _check_path(i, step, geo, cell, q, T_cube, holds, resolution, report)
        if step.skill in ("Grasp", "Turn", "Transfer"):
            holds = list(world.holds)
            _check_agreement(i, step.skill, cell, q, T_cube, world, report)
        if progress is not None:
            progress(i + 1, len(steps))


def _check_path(i, step, geo, cell, q, T_cube, holds, resolution, report) -> np.ndarray:
    """Sample one step's path (moving q[arm] to its end); returns the cube's pose at the end."""
    arm = step.arm
    path = np.asarray(step.path)
    if np.abs(path[0] - q[arm]).max() > 1e-6:
        report.add("dense", i, step.skill, f"the path starts away from where arm {arm} is")
    carrier = None
    if step.skill == "Transfer":
        carrier = arm
    elif step.skill == "Turn":
        carrier = next(k for k in (0, 1) if holds[k] is not None and holds[k].depth == 2)
        _check_turn(i, cell, arm, path, T_cube, report)
        _check_turn_closure(i, cell, step, q, T_cube, 1 - carrier, report)
    T_rel = (
        inverse(cell.arms[carrier].base @ _KINEMATICS.of(cell.arms[carrier].robot).tool_pose(q[carrier])) @ T_cube
        if carrier is not None
        else None
    )
    for qs in _samples(path, resolution):
        report.samples += 1
        _check_limits(i, step.skill, cell, arm, qs, report)
        q_now = list(q)
        q_now[arm] = qs
        if carrier is not None:
            T_cube = (
                cell.arms[carrier].base @ _KINEMATICS.of(cell.arms[carrier].robot).tool_pose(q_now[carrier]) @ T_rel
            )
        _check_sample(i, step.skill, geo, arm, q_now, T_cube, holds, report)
    q[arm] = path[-1].copy()
    return T_cube


def _check_agreement(i, skill, cell, q, T_cube, world: CubeWorld, report):
    """The cube where the symbolic state says, turned as it says, each gripper
    at the grasp frame of the grasp it is said to hold."""
    place = cell.handling_point if world.place == "hands" else cell.stand
    if np.abs(T_cube[:3, 3] - place).max() > 1e-6:
        report.add(
            "dense",
            i,
            skill,
            f"the cube is {np.abs(T_cube[:3, 3] - place).max():.2e} m from the {world.place} position",
        )
    if np.abs(T_cube[:3, :3] - ROTATIONS[world.orientation]).max() > 1e-6:
        report.add("dense", i, skill, "the cube's orientation differs from the symbolic one")
    for arm, grasp in enumerate(world.holds):
        if grasp is not None:
            _check_grasp(i, cell, arm, q[arm], T_cube, grasp, report, skill)


def _samples(path: np.ndarray, resolution: float):
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(np.abs(b - a).max() / resolution)))
        for s in np.arange(n) / n:
            yield a + s * (b - a)
    yield path[-1]


def _check_limits(i, skill, cell, arm, qs, report):
    lim = cell.arms[arm].robot.limits
    excess = float(max(np.max(qs - lim.upper), np.max(lim.lower - qs), 0.0))
    report.max_limit_excess = max(report.max_limit_excess, excess)
    if excess > 1e-9 and not any(v.step == i and "limit" in v.reason for v in report.of("dense")):
        report.add("dense", i, skill, f"arm {arm} beyond its joint limits by {excess:.2e} rad")


def _check_sample(i, skill, geo: _Geometry, arm, q_now, T_cube, holds, report):
    """Distances of the moving arm (and the cube) at one sample; contact is
    allowed only between a gripper and the cube it holds, and between the
    cube and the stand's table top it rests on."""
    mine = geo.arm_parts(arm, q_now[arm])
    other = geo.arm_parts(1 - arm, q_now[1 - arm])
    cube_tf = _tf(T_cube)
    worst = np.inf
    for shape, tf, gripper in mine:
        worst = min(worst, geo.distance(shape, tf, geo.table, geo.table_tf))
        if not (gripper and holds[arm] is not None):
            worst = min(worst, geo.distance(shape, tf, geo.cube, cube_tf))
        for oshape, otf, ogripper in other:
            if gripper and ogripper and holds[arm] is not None and holds[1 - arm] is not None:
                continue  # two grippers at one cube: checked against the cube, not each other
            worst = min(worst, geo.distance(shape, tf, oshape, otf))
    for oshape, otf, ogripper in other:
        if not (ogripper and holds[1 - arm] is not None):
            worst = min(worst, geo.distance(geo.cube, cube_tf, oshape, otf))
    table_gap = geo.distance(geo.cube, cube_tf, geo.table, geo.table_tf)
    report.min_clearance = min(report.min_clearance, worst)
    if worst < 0 or table_gap < -1e-6:
        what = "the cube goes into the table" if table_gap < -1e-6 else f"penetration {worst * 1000:.1f} mm"
        if not any(v.step == i and "collision" in v.reason for v in report.of("dense")):
            report.add("dense", i, skill, f"collision of arm {arm}: {what}")


def _check_turn(i, cell, arm, path, T_cube, report):
    if np.abs(path[:, :-1] - path[0, :-1]).max() > 1e-9:
        report.add("dense", i, "Turn", "joints other than the wrist roll move")
    T = cell.arms[arm].base @ _KINEMATICS.of(cell.arms[arm].robot).tool_pose(path[0])
    off_axis = np.linalg.norm(np.cross(T[:3, 2], T_cube[:3, 3] - T[:3, 3]))
    if off_axis > 1e-6:
        report.add("dense", i, "Turn", f"the wrist axis misses the cube centre by {off_axis:.2e} m")


def _check_turn_closure(i, cell, step, q, T_cube, layer_holder: int, report):
    """The turn as the closed chain it is: both arms, the cube, and its
    turning layer as a passive revolute joint about the face's normal
    (manipla.chain's mechanism model); the closure residual must vanish
    along the whole turn, with the layer angle following the wrist roll."""
    from manipla.chain.mechanism import Arm, Mechanism, PassiveJoint

    face, quarters = step.params.face, step.params.quarters
    layer = PassiveJoint("layer", NORMALS[face].astype(float), np.zeros(3), -np.pi, np.pi)
    arms = [
        Arm(
            a.robot,
            a.base,
            inverse(T_cube) @ a.base @ _KINEMATICS.of(a.robot).tool_pose(q[k]),
            layer if k == layer_holder else None,
        )
        for k, a in enumerate(cell.arms)
    ]
    chain = Mechanism(arms, [], [])
    path = np.asarray(step.path)
    sweep = path[-1, -1] - path[0, -1]
    worst = 0.0
    for qs in path:
        joints = list(q)
        joints[step.arm] = qs
        theta = quarters * np.pi / 2 * (qs[-1] - path[0, -1]) / sweep
        worst = max(worst, float(np.abs(chain.closure(np.concatenate([joints[0], joints[1], [theta]]))).max()))
    report.max_turn_closure = max(report.max_turn_closure, worst)
    if worst > CLOSURE_TOL:
        report.add("dense", i, "Turn", f"the closed chain opens by {worst:.1e}")


def _check_grasp(i, cell, arm, q, T_cube, grasp: Grasp, report, skill="Grasp"):
    """The tool at the grasp frame, backed off so the fingertips stop short
    of the gripped layers (tip gap)."""
    g, s = cell.gripper, cell.cube_size
    expected = T_cube @ grasp_frame(grasp, s) @ pose([0, 0, -(g.finger_length - grasp.depth * s / 6 + g.tip_gap)])
    T = cell.arms[arm].base @ _KINEMATICS.of(cell.arms[arm].robot).tool_pose(q)
    err = max(np.abs(T[:3, 3] - expected[:3, 3]).max(), np.abs(T[:3, :3] - expected[:3, :3]).max())
    if err > 1e-6:
        report.add("dense", i, skill, f"arm {arm} is {err:.2e} away from grasp {grasp.name}")
