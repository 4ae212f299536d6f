"""The geometry replay: a sticker model of the cube driven by the plan's joint paths alone.

Nothing here reads a step's parameters to decide what the cube does: the
54 stickers are points (with outward normals) on the cube, placed from the
plan's facelets at the cube's position on the stand; the arms' tool poses
come from MuJoCo's forward kinematics (``mj_kinematics`` on each arm's own
MJCF, compiled with ``mujoco.MjSpec``, posed at the cell file's base), not
from the planner's Pinocchio model. A gripper closes (at the end of a Grasp)
on whatever its fingers reach: the face its approach axis points into and
the layers its fingertips span; it opens at the start of a Release. When an
arm moves:

- holding nothing, it moves nothing;
- holding the cube alone, the whole cube follows its gripper;
- holding it while the other arm holds it too, its gripper must turn about
  the axis of its held layers through the cube's centre, with the two grips
  splitting the cube's three layers on that axis between them (one and two):
  the gripper's layers then turn with it, the other arm's stay. Any other
  motion tears the cube, and the replay stops there.

A gripper that lets go of a cube nobody else holds must leave it resting at
the stand. At the end, ``solved`` means each face's nine stickers show one
colour and the cube's centre is back at the stand position (the plan's
Localize ``cube_position_m``, else the cell's stand). Where a step is
labelled a Turn, the face and quarters the geometry turned must be the ones
its label names (a label is what the executive's force control and the
symbolic layer read).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from .cell import Cell

# Tolerances, each with its source:
JOINT_TOL = 1e-12  # rad: the plan file rounds joint values to 1e-12 rad (SkillStep.to_dict)
POSE_TOL = 1e-6  # m and rad: the planner's IK meets poses to 1e-7 (ik.solve_ik), summed over
# the pose error's six components; grasps have been judged to 1e-6 (check.py)
SAMPLE_STEP = 0.05  # rad: the largest joint step between samples of a motion made while both arms hold

FACES = "URFDLB"
# Outward normal, and the directions of a face's columns and rows as its nine facelets are read
# (the solver's facelet order: each face seen from outside, U with B at the top, D with F at the top,
# the four side faces with U at the top). Cube frame: +x R, +y B, +z U.
_LAYOUT = {
    "U": ((0, 0, 1), (1, 0, 0), (0, -1, 0)),
    "R": ((1, 0, 0), (0, 1, 0), (0, 0, -1)),
    "F": ((0, -1, 0), (1, 0, 0), (0, 0, -1)),
    "D": ((0, 0, -1), (1, 0, 0), (0, 1, 0)),
    "L": ((-1, 0, 0), (0, -1, 0), (0, 0, -1)),
    "B": ((0, 1, 0), (-1, 0, 0), (0, 0, -1)),
}


def sticker_layout() -> tuple[np.ndarray, np.ndarray]:
    """(cubie index (54×3, entries −1, 0, 1), outward normal (54×3)) of each facelet, in the solver's order."""
    cubies, normals = [], []
    for face in FACES:
        n, right, down = (np.array(v, float) for v in _LAYOUT[face])
        for k in range(9):
            row, col = divmod(k, 3)
            cubies.append(n + (col - 1) * right + (row - 1) * down)
            normals.append(n)
    return np.array(cubies), np.array(normals)


def read_facelets(
    points: np.ndarray,
    normals: np.ndarray,
    colours: list[str],
    centre: np.ndarray,
    size: float,
    R: np.ndarray | None = None,
) -> str:
    """The facelet string of stickers posed in a frame with axes R (default: the world's) at `centre`
    (the inverse of the layout)."""
    R = np.eye(3) if R is None else R
    cubies, layout_normals = sticker_layout()
    local_p = (points - centre) @ R
    local_n = normals @ R
    out = []
    for cubie, n in zip(cubies, layout_normals):
        target = cubie * size / 3 + n * size / 6
        k = int(np.argmin(np.linalg.norm(local_p - target, axis=1) + np.linalg.norm(local_n - n, axis=1)))
        out.append(colours[k])
    return "".join(out)


class ArmKinematics:
    """One arm's tool pose by MuJoCo forward kinematics on its own robot file."""

    def __init__(self, robot_file: Path, tool_frame: str, base_xyz, base_rpy_deg):
        spec = mujoco.MjSpec.from_file(str(robot_file))
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, tool_frame)
        self.body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, tool_frame)
        if self.site < 0 and self.body < 0:
            raise ValueError(f"{robot_file.name}: no site or body named {tool_frame!r} (the cell's tool frame)")
        quat = np.zeros(4)
        mujoco.mju_euler2Quat(quat, np.radians(np.asarray(base_rpy_deg, float)), "XYZ")  # R = Rz·Ry·Rx
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, quat)
        self.base = np.eye(4)
        self.base[:3, :3] = R.reshape(3, 3)
        self.base[:3, 3] = base_xyz
        m = self.model
        self.nq = m.nq
        self.lower = np.where(m.jnt_limited.astype(bool), m.jnt_range[:, 0], -np.inf)
        self.upper = np.where(m.jnt_limited.astype(bool), m.jnt_range[:, 1], np.inf)
        self.velocity = self._numeric("velocity_limit")
        self.acceleration = self._numeric("acceleration_limit")

    def _numeric(self, name: str) -> np.ndarray | None:
        """A per-joint limit from the file's <custom><numeric>, None where the file gives none."""
        k = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
        if k < 0:
            return None
        adr, size = self.model.numeric_adr[k], self.model.numeric_size[k]
        values = np.array(self.model.numeric_data[adr : adr + size], float)
        return values if size == self.nq else None

    def tool(self, q) -> np.ndarray:
        self.data.qpos[:] = q
        mujoco.mj_kinematics(self.model, self.data)
        T = np.eye(4)
        if self.site >= 0:
            T[:3, :3] = self.data.site_xmat[self.site].reshape(3, 3)
            T[:3, 3] = self.data.site_xpos[self.site]
        else:
            T[:3, :3] = self.data.xmat[self.body].reshape(3, 3)
            T[:3, 3] = self.data.xpos[self.body]
        return self.base @ T


def arm_kinematics(cell: Cell) -> list[ArmKinematics]:
    """Both arms, from the robot files and base poses the cell file names."""
    out = []
    for arm, spec in zip(cell.arms, cell.source["arms"]):
        if arm.robot_file is None:
            raise ValueError(f"arm {arm.name}: the cell does not say which robot file it was read from")
        base = spec["base"]
        out.append(ArmKinematics(arm.robot_file, arm.tool_frame, base["xyz_m"], base.get("rpy_deg", [0, 0, 0])))
    return out


@dataclass
class Grip:
    """What a closed gripper holds: the layers from the face its approach axis points into."""

    layers: int


@dataclass
class GeometryResult:
    findings: list[tuple[int | None, str]] = field(default_factory=list)
    solved: bool = False
    stopped_at: int | None = None  # the step where the cube was torn or dropped
    final_facelets: str | None = None  # read in the world's axes, where the cube is axis-aligned
    turns: list[tuple[int, str, int, int]] = field(default_factory=list)  # (step, face, quarters, layers the
    # rolling gripper holds: 1 its face, 2 the rest) as turned


class _Cube:
    def __init__(self, facelets: str, centre: np.ndarray, size: float):
        cubies, normals = sticker_layout()
        self.size = size
        self.colours = list(facelets)
        self.points = centre + cubies * size / 3 + normals * size / 6
        self.normals = normals.copy()

    @property
    def centre(self) -> np.ndarray:
        return self.points.mean(axis=0)  # the stickers are symmetric about the cube's centre

    def move(self, D: np.ndarray, which=slice(None)) -> None:
        self.points[which] = self.points[which] @ D[:3, :3].T + D[:3, 3]
        self.normals[which] = self.normals[which] @ D[:3, :3].T

    def layer_of(self, axis: np.ndarray) -> np.ndarray:
        """Each sticker's cubie layer along `axis` (a unit vector through the centre): −1, 0 or 1."""
        cubie = self.points - self.normals * self.size / 6 - self.centre
        return np.rint(cubie @ axis / (self.size / 3)).astype(int)

    def centre_colour(self, outward: np.ndarray) -> str:
        target = self.centre + outward * self.size / 2
        return self.colours[int(np.argmin(np.linalg.norm(self.points - target, axis=1)))]

    def axis_aligned(self) -> bool:
        return bool(np.all(np.abs(np.abs(self.normals).max(axis=1) - 1) <= POSE_TOL))


def _rotation_angle(R: np.ndarray, axis: np.ndarray) -> float:
    """Signed angle of a rotation R about `axis` (right hand), for R that keeps the axis."""
    u = np.cross(axis, [1.0, 0, 0] if abs(axis[0]) < 0.9 else [0, 1.0, 0])
    u /= np.linalg.norm(u)
    v = R @ u
    return math.atan2(float(axis @ np.cross(u, v)), float(u @ v))


def _samples(path: np.ndarray, step: float):
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(np.abs(b - a).max() / step)))
        for s in np.arange(1, n + 1) / n:
            yield a + s * (b - a)


def _grip(cube: _Cube, T: np.ndarray, cell: Cell) -> tuple[Grip | None, str | None]:
    """What a gripper at tool pose T closes on: the face its approach axis (tool z) points into, centred
    on the face's axis, the jaws (tool x) along a cube axis, the fingertips spanning one or two layers and
    stopping at least the cell's tip gap short of the next layer (else they catch it)."""
    g, s = cell.gripper, cube.size
    approach, jaws = T[:3, 2], T[:3, 0]
    c = cube.centre
    face = int(np.argmax(cube.normals @ -approach))
    n = cube.normals[face]
    if 1 - float(n @ -approach) > POSE_TOL:
        off = math.degrees(math.acos(min(1.0, float(n @ -approach))))
        return None, f"its approach axis is {off:.2f}° off every face normal"
    r = T[:3, 3] - c
    lateral = float(np.linalg.norm(r - (r @ n) * n))
    if lateral > POSE_TOL:
        return None, f"its axis passes {lateral * 1000:.3f} mm from the cube's centre"
    if np.abs(cube.normals @ jaws).max() < 1 - POSE_TOL:
        return None, "its jaws close across no pair of the cube's faces"
    reach = s / 2 + g.finger_length - float(r @ n)  # how far the fingertips reach in from the face
    layers = math.ceil(reach / (s / 3) - POSE_TOL / s)
    if reach <= 0:
        return None, f"its fingertips stop {-reach * 1000:.2f} mm outside the face"
    if layers > 2:
        return None, f"its fingertips reach {reach * 1000:.2f} mm in: into the third layer"
    short = layers * s / 3 - reach
    if short < g.tip_gap - POSE_TOL:
        return None, (
            f"its fingertips stop {short * 1000:.2f} mm short of layer {layers + 1}, "
            f"under the cell's tip gap of {g.tip_gap * 1000:.1f} mm: they catch it"
        )
    if reach - (layers - 1) * s / 3 < s / 6:
        cover = reach - (layers - 1) * s / 3
        return None, f"its fingers cover less than half of layer {layers} ({cover * 1000:.2f} mm)"
    return Grip(layers), None


def replay_geometry(
    data: dict, cell: Cell, stand: np.ndarray, arms: list[ArmKinematics] | None = None
) -> GeometryResult:
    """Replay the plan's joint paths on the sticker model (in the order of the steps' start times)."""
    result = GeometryResult()
    steps = data["steps"]
    if arms is None:
        try:
            arms = arm_kinematics(cell)
        except (ValueError, OSError) as exc:
            result.findings.append((None, f"no independent kinematics: {exc}"))
            return result
    facelets = data["facelets"]
    if (
        len(facelets) != 54
        or sorted(facelets) != sorted(FACES * 9)
        or "".join(facelets[9 * k + 4] for k in range(6)) != FACES
    ):
        result.findings.append(
            (None, f"the facelets {facelets!r} are not a cube's (9 of each colour, centres {FACES})")
        )
        return result
    cube = _Cube(facelets, np.asarray(stand, float), cell.cube_size)
    q = [np.asarray(arm.home, float).copy() for arm in cell.arms]
    grips: list[Grip | None] = [None, None]
    order = sorted(range(len(steps)), key=lambda i: (steps[i]["start"], i))
    for i in order:
        step = steps[i]
        arm, skill = step["arm"], step["skill"]
        if arm is None:
            continue
        if skill == "Release":
            grips[arm] = None
            if grips[1 - arm] is None:
                off = float(np.linalg.norm(cube.centre - stand))
                if off > POSE_TOL or not cube.axis_aligned():
                    result.findings.append(
                        (
                            i,
                            f"arm {arm} lets go of the cube with no other grip on it, "
                            f"{off * 1000:.2f} mm from the stand: it falls",
                        )
                    )
                    result.stopped_at = i
                    return result
        if step.get("path") is not None:
            path = np.asarray(step["path"], float)
            if path.ndim != 2 or path.shape[1] != arms[arm].nq:
                result.findings.append((i, f"the path is not a list of {arms[arm].nq}-joint configurations"))
                result.stopped_at = i
                return result
            gap = float(np.abs(path[0] - q[arm]).max())
            if gap > JOINT_TOL:
                result.findings.append(
                    (
                        i,
                        f"the path starts {gap:.3g} rad from where arm {arm} is "
                        f"(the replay moves it there in a straight line first)",
                    )
                )
                path = np.vstack([q[arm], path])
            below = np.maximum(arms[arm].lower - path, 0).max()
            above = np.maximum(path - arms[arm].upper, 0).max()
            if max(below, above) > JOINT_TOL:
                result.findings.append(
                    (i, f"arm {arm} goes {max(below, above):.3g} rad beyond its joint range (its robot file)")
                )
            torn = _move(i, step, arm, path, arms, q, grips, cube, result)
            q[arm] = path[-1].copy()
            if torn:
                result.stopped_at = i
                return result
            if skill == "Transfer":
                _judge_transfer(i, step, arm, grips, cube, cell, stand, result)
        if skill == "Grasp":
            grip, why = _grip(cube, arms[arm].tool(q[arm]), cell)
            if grip is None:
                result.findings.append((i, f"arm {arm} closes its gripper on no layer of the cube: {why}"))
            grips[arm] = grip
    _judge_end(cube, stand, result)
    return result


def _move(i, step, arm, path, arms, q, grips, cube: _Cube, result: GeometryResult) -> bool:
    """Move `arm` along `path` and the cube with it; True where the motion tears the cube."""
    T0 = arms[arm].tool(path[0])
    other = 1 - arm
    labelled_turn = step["skill"] == "Turn"
    if grips[arm] is None:
        if labelled_turn:
            result.findings.append(
                (i, f"the step is labelled a turn of {step['params'].get('face')}, but arm {arm} holds nothing")
            )
        return False
    if grips[other] is None:  # alone: the cube follows the gripper
        D = arms[arm].tool(path[-1]) @ np.linalg.inv(T0)
        cube.move(D)
        if labelled_turn:
            result.findings.append(
                (
                    i,
                    f"the step is labelled a turn of {step['params'].get('face')}, "
                    f"but arm {1 - arm} does not hold the cube: it turns whole",
                )
            )
        return False
    # Both hold: the only motion the cube allows is a turn of this gripper's layers about their axis.
    axis = -T0[:3, 2]  # the outward normal of the face this arm grips
    c = cube.centre
    theta, moved = 0.0, False
    other_axis = -arms[other].tool(q[other])[:3, 2]
    split = 1 + float(axis @ other_axis) <= POSE_TOL and grips[arm].layers + grips[other].layers == 3
    for qs in _samples(path, SAMPLE_STEP):
        D = arms[arm].tool(qs) @ np.linalg.inv(T0)
        shift = float(np.linalg.norm(D[:3, :3] @ c + D[:3, 3] - c))
        tilt = float(np.linalg.norm(D[:3, :3] @ axis - axis))
        angle = _rotation_angle(D[:3, :3], axis)
        if shift > POSE_TOL or tilt > POSE_TOL:
            result.findings.append(
                (
                    i,
                    f"arm {arm} moves its gripper while arm {other} holds the cube, other than "
                    f"about its grip's axis through the centre ({shift * 1000:.2f} mm, "
                    f"{math.degrees(tilt):.2f}° off): the cube is torn apart",
                )
            )
            return True
        if abs(angle) > POSE_TOL and not split:
            why = (
                "on crossing axes"
                if 1 + float(axis @ other_axis) > POSE_TOL
                else f"by {grips[arm].layers} and {grips[other].layers} of the axis's three layers"
            )
            result.findings.append(
                (
                    i,
                    f"arm {arm} rolls its gripper while the two grips hold the cube {why}: "
                    f"no layer can turn, the cube is torn apart",
                )
            )
            return True
        theta += math.remainder(angle - theta, 2 * math.pi)
        moved = moved or abs(angle) > POSE_TOL
    turning = cube.layer_of(axis) >= 2 - grips[arm].layers
    D = arms[arm].tool(path[-1]) @ np.linalg.inv(T0)
    cube.move(D, turning)
    quarters = round(theta / (math.pi / 2))
    if moved and abs(theta - quarters * math.pi / 2) > POSE_TOL:
        result.findings.append(
            (i, f"the layer stops at {math.degrees(theta):.2f}°, not a whole number of quarter turns: the cube jams")
        )
    face_axis = axis if grips[arm].layers == 1 else -axis
    face = cube.centre_colour(face_axis)
    if moved:
        result.turns.append((i, face, quarters, grips[arm].layers))
    if labelled_turn:
        want_face, want = step["params"].get("face"), step["params"].get("quarters")
        if not moved or quarters == 0:
            result.findings.append((i, f"the step is labelled a turn of {want_face}, but no layer turns"))
        elif (face, quarters) != (want_face, want):
            result.findings.append(
                (
                    i,
                    f"the label says face {want_face} by {want:+d} quarters, the geometry turns "
                    f"face {face} by {quarters:+d} (about its outward normal)",
                )
            )
    elif moved:
        result.findings.append(
            (i, f"a {step['skill']} step turns face {face} by {quarters:+d} quarters (its label says no turn)")
        )
    return False


def _judge_transfer(i, step, arm, grips, cube: _Cube, cell: Cell, stand, result: GeometryResult) -> None:
    """A step labelled a Transfer must carry the cube to the place its label names: the cell's handling
    point ("hands") or the stand, faces aligned with the world's axes."""
    place = step["params"].get("place")
    if grips[arm] is None:
        result.findings.append(
            (i, f"the step is labelled a transfer, but arm {arm} holds nothing: the cube stays where it is")
        )
        return
    target = {"hands": cell.handling_point, "stand": stand}.get(place)
    if target is None:
        return
    off = float(np.linalg.norm(cube.centre - target))
    if off > POSE_TOL:
        where = "the handling point" if place == "hands" else "the stand"
        result.findings.append((i, f"the transfer leaves the cube {off * 1000:.2f} mm from {where} its label names"))
    elif not cube.axis_aligned():
        result.findings.append((i, "the transfer leaves the cube with its faces off the world's axes"))


def _judge_end(cube: _Cube, stand: np.ndarray, result: GeometryResult) -> None:
    off = float(np.linalg.norm(cube.centre - stand))
    if not cube.axis_aligned():
        result.findings.append((None, "the cube ends with its faces not aligned with the world's axes"))
        return
    faces: dict[tuple[int, ...], list[str]] = {}
    for n, colour in zip(np.rint(cube.normals).astype(int), cube.colours):
        faces.setdefault(tuple(n), []).append(colour)
    mixed = sorted("".join(sorted(set(v))) for v in faces.values() if len(set(v)) > 1)
    result.final_facelets = read_facelets(cube.points, cube.normals, cube.colours, cube.centre, cube.size)
    if off > POSE_TOL:
        result.findings.append((None, f"the cube ends {off * 1000:.2f} mm from the stand position"))
    if mixed:
        result.findings.append(
            (None, f"the cube is not solved: {len(mixed)} faces show more than one colour ({', '.join(mixed)})")
        )
    result.solved = off <= POSE_TOL and not mixed
