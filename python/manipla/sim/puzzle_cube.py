"""A physical 3×3×3 puzzle cube for MuJoCo: 26 cubies around a core, layers that turn by contact.

Mechanism (after MuJoCo's own puzzle-cube model): every cubie is a body
jointed to the core at the cube's centre — the six centres by a hinge about
their face axis (a real centre is screwed to the core), the twelve edges and
eight corners by ball joints — so each cubie can only move on its sphere
about the centre. Everything else is contact between the cubies' boxes,
with friction: a layer turns when its cubies are pushed round together (by
fingers, or by its neighbours), and only an aligned layer can, since a
layer at 45° locks the cubies its neighbours would have to carry. A
rounding gap between the cubies leaves them a little play.

The detent: real cubes click into place at every quarter turn. Here every
cubie carries a periodic spring toward its nearest quarter orientation
(`detent_torques`: k·sin(4a)/4 back for a turn a off, zero and stable at
every multiple of 90°, strongest at 22.5°, zero again at 45°), which also
takes up the play a cubie has between its neighbours, as a real cube's
sprung core does.

Cube frame (the core's body frame): +x is R, +y is B, +z is U, so F is −y,
L is −x and D is −z. Stickers are visual geoms (no collision) coloured by
the face they show when solved: U white, R red, F green, D yellow, L orange,
B blue. `read_state` turns the cubies' poses into the 54-sticker facelet
string and each layer's misalignment: the simulation's ground truth, for
tests and reports — a controller reads cameras and sensors instead.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import mujoco
import numpy as np

EDGE = 0.057  # m, the cell's cube
MASS = 0.09  # kg, a speed cube's weight
GAP = 0.0002  # m between neighbouring cubies: the play of a worn-in cube
CHAMFER = 0.001  # m bevel on every cubie edge: what lets a layer ride over a sagging neighbour
FRICTION = 0.25  # cubie on cubie (plastic on plastic, lubricated)
DETENT_STIFFNESS = 0.004  # N·m/rad per cubie near a quarter position: a light click
# Joint terms of every cubie. The armature (reflected inertia, kg·m²) is far above a 3 g cubie's own
# (~3e-6 about the centre): it keeps contact between such light bodies stable at a 1 ms step, and
# makes a layer respond like a heavier, well-damped one — which the fingers turning it do not feel,
# since they are position-controlled.
ARMATURE = 1e-4
DAMPING = 5e-4  # N·m·s/rad
FRICTION_LOSS = 5e-5  # N·m
# Cubie-on-cubie contact as a spring and damper of its own (MuJoCo's solref with negative entries:
# stiffness 1/s² and damping 1/s of the reference acceleration −b·v − k·r, in the constraint's own
# mass-normalised units). The default, a time constant, was so soft for 3 g cubies that a 20 N
# grip pushed them millimetres into each other.
CUBIE_SOLREF = (-2e4, -50.0)
# Collision bits: cubies collide with each other (bit 4) and with ordinary geoms (bit 1), but not
# with fingers, which touch them through explicit contact pairs of their own (sim.gripper).
CUBIE_CONTYPE, CUBIE_CONAFFINITY = 4, 5
ALIGNED_DEG = 5.0  # a layer more than this off a quarter position is misaligned

FACES = "URFDLB"
AXES = {"U": (0, 0, 1), "R": (1, 0, 0), "F": (0, -1, 0), "D": (0, 0, -1), "L": (-1, 0, 0), "B": (0, 1, 0)}
COLOURS = {
    "U": (0.95, 0.95, 0.95),
    "R": (0.8, 0.05, 0.05),
    "F": (0.0, 0.6, 0.2),
    "D": (1.0, 0.85, 0.0),
    "L": (1.0, 0.45, 0.0),
    "B": (0.0, 0.25, 0.8),
}
PLASTIC = (0.08, 0.08, 0.08)

# Each face's facelets, read row by row as seen from outside (Kociemba's order):
# (column axis, row axis) as cube-frame directions; column and row 0 at the
# (−column, −row) corner. U: columns along +x, rows along −y (B row first), …
_READING = {
    "U": ((1, 0, 0), (0, -1, 0)),
    "R": ((0, 1, 0), (0, 0, -1)),
    "F": ((1, 0, 0), (0, 0, -1)),
    "D": ((1, 0, 0), (0, 1, 0)),
    "L": ((0, -1, 0), (0, 0, -1)),
    "B": ((-1, 0, 0), (0, 0, -1)),
}


def _face_of(direction) -> str:
    return next(f for f, axis in AXES.items() if tuple(int(v) for v in direction) == axis)


def facelet_index(face: str, position) -> int:
    """0..53: the facelet of `face` at cubie grid position (each coordinate −1, 0 or 1)."""
    column, row = (np.asarray(a) for a in _READING[face])
    p = np.asarray(position)
    return FACES.index(face) * 9 + 3 * int(row @ p + 1) + int(column @ p + 1)


def cubie_geoms(name: str = "cube") -> list[str]:
    """The names of a cube's 26 collision boxes (what fingers are paired with)."""
    return [f"{name}/{_cubie_name(home)}/box" for home in _grid()]


@dataclass(frozen=True)
class Cubie:
    name: str
    home: tuple[int, int, int]  # grid position when solved
    body: int  # MuJoCo body id
    joint: int  # MuJoCo joint id (hinge for centres, ball otherwise)
    stickers: tuple[str, ...]  # the faces it shows when solved


@dataclass(frozen=True)
class PuzzleCube:
    """Where a compiled cube lives in a model (ids are MuJoCo's)."""

    name: str
    edge: float
    core: int
    cubies: tuple[Cubie, ...]
    _bodies: np.ndarray = field(init=False, repr=False, compare=False)  # the cubies' body ids, in order
    _dofs: tuple | None = field(default=None, repr=False, compare=False)  # detent's index arrays, made once

    def __post_init__(self):
        object.__setattr__(self, "_bodies", np.array([c.body for c in self.cubies]))

    @property
    def pitch(self) -> float:
        return self.edge / 3

    @classmethod
    def find(cls, model: mujoco.MjModel, name: str = "cube") -> PuzzleCube:
        """The cube `add_to` built under `name`, in a compiled model."""
        core = model.body(f"{name}/core").id
        cubies = []
        for home in _grid():
            body = model.body(f"{name}/{_cubie_name(home)}")
            stickers = tuple(_face_of(d) for d in _outward(home))
            cubies.append(Cubie(body.name, home, body.id, int(model.body_jntadr[body.id]), stickers))
        edge = 3 * float(np.abs(model.body_pos[cubies[0].body]).max())  # a corner sits one pitch out
        return cls(name, edge, core, tuple(cubies))

    def detent(self, model: mujoco.MjModel, data: mujoco.MjData, stiffness: float = DETENT_STIFFNESS) -> None:
        """Set the detent springs' torques on every cubie's joint (call before each physics step)."""
        rotations = self.relative_rotations(data)
        torques = detent_torques(rotations, stiffness)  # cube frame
        local = (rotations.transpose(0, 2, 1) @ torques[:, :, None])[:, :, 0]  # a ball's dofs: the cubie's frame
        hinges, balls = self._detent_dofs(model)
        data.qfrc_applied[hinges[0]] = np.einsum("nj,nj->n", torques[hinges[1]], hinges[2])
        data.qfrc_applied[balls[0]] = local[balls[1]].ravel()

    def _detent_dofs(self, model: mujoco.MjModel):
        """(hinge dofs, their cubies, their axes) and (ball dofs in order, their cubies)."""
        if self._dofs is None:
            centres = [i for i, c in enumerate(self.cubies) if sum(map(abs, c.home)) == 1]
            others = [i for i, c in enumerate(self.cubies) if sum(map(abs, c.home)) > 1]
            hinge_dofs = np.array([model.jnt_dofadr[self.cubies[i].joint] for i in centres])
            axes = np.array([self.cubies[i].home for i in centres], float)
            ball_dofs = np.array([model.jnt_dofadr[self.cubies[i].joint] + k for i in others for k in range(3)])
            object.__setattr__(self, "_dofs", ((hinge_dofs, np.array(centres), axes), (ball_dofs, np.array(others))))
        return self._dofs

    def relative_rotations(self, data: mujoco.MjData) -> np.ndarray:
        """(26, 3, 3): every cubie's rotation in the cube (core) frame."""
        core = data.xmat[self.core].reshape(3, 3)
        return core.T @ data.xmat[self._bodies].reshape(-1, 3, 3)

    def relative_rotation(self, data: mujoco.MjData, cubie: Cubie) -> np.ndarray:
        """The cubie's rotation in the cube (core) frame."""
        core = data.xmat[self.core].reshape(3, 3)
        return core.T @ data.xmat[cubie.body].reshape(3, 3)


def detent_torques(rotations: np.ndarray, stiffness: float) -> np.ndarray:
    """(n, 3) torques (cube frame) turning each of (n, 3, 3) cubie rotations toward the nearest
    quarter orientation.

    They come from the potential V(R) = −(k/8)·Σᵢⱼ Rᵢⱼ⁴, which is lowest
    exactly at the 24 rotations with entries in {−1, 0, 1} (cubic symmetry):
    for a turn by a about a face axis it is −(k/8)(3 − sin²2a), so the torque
    is −(k/4)·sin 4a — stiffness k near alignment, none at 45°. Smooth
    everywhere, no snapping: τ = (k/2)·vee(M − Mᵀ) with M = R·(R∘³)ᵀ."""
    m = rotations @ (rotations * rotations * rotations).transpose(0, 2, 1)
    skew = m - m.transpose(0, 2, 1)
    return 0.5 * stiffness * skew[:, [1, 2, 0], [2, 0, 1]]


def _grid() -> list[tuple[int, int, int]]:
    return [(x, y, z) for x, y, z in itertools.product((-1, 0, 1), repeat=3) if (x, y, z) != (0, 0, 0)]


def _outward(home) -> list[tuple[int, ...]]:
    return [tuple(int(i == axis) * home[axis] for i in range(3)) for axis in range(3) if home[axis]]


def _cubie_name(home) -> str:
    return "cubie_" + "".join("n0p"[v + 1] for v in home)


def chamfered_box(half: float, chamfer: float) -> np.ndarray:
    """The 24 vertices of a cube of half-size `half` with every edge bevelled by `chamfer`
    (its convex hull): the corners of each face's square inset by `chamfer`, so each vertex has
    one coordinate at ±half and two at ±(half − chamfer)."""
    vertices = []
    for axis in range(3):
        for signs in itertools.product((1, -1), repeat=3):
            vertex = np.full(3, half - chamfer) * signs
            vertex[axis] = signs[axis] * half
            vertices.append(vertex)
    return np.array(vertices)


def add_to(
    spec: mujoco.MjSpec,
    name: str = "cube",
    pos=(0, 0, 0),
    quat=(1, 0, 0, 0),
    edge: float = EDGE,
    mass: float = MASS,
    free: bool = True,
    parent: mujoco.MjsBody | None = None,
) -> mujoco.MjsBody:
    """Add a solved cube to `spec`, under `parent` (the world unless given), a free body unless
    `free` is False: returns its core."""
    if not 0.01 <= edge <= 0.2:
        raise ValueError(f"cube edge: {edge} m is not between 0.01 and 0.2 m")
    if not 0 < mass <= 5:
        raise ValueError(f"cube mass: {mass} kg is not in (0, 5]")
    pitch = edge / 3
    half = pitch / 2 - GAP / 2
    mesh = f"{name}/cubie"
    spec.add_mesh(name=mesh, uservert=chamfered_box(half, CHAMFER).ravel().tolist())
    core = (parent or spec.worldbody).add_body(name=f"{name}/core", pos=list(pos), quat=list(quat))
    if free:
        core.add_freejoint(name=f"{name}/free")
    cubie_mass = mass * 0.9 / 26
    core.add_geom(
        type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[pitch * 0.6, 0, 0], mass=mass * 0.1, contype=0, conaffinity=0, group=3
    )
    for home in _grid():
        offset = np.asarray(home, float) * pitch
        body = core.add_body(name=f"{name}/{_cubie_name(home)}", pos=offset)
        centre = sum(map(abs, home)) == 1
        joint = body.add_joint(
            name=f"{name}/{_cubie_name(home)}/joint",
            pos=-offset,
            type=mujoco.mjtJoint.mjJNT_HINGE if centre else mujoco.mjtJoint.mjJNT_BALL,
            damping=DAMPING,
            frictionloss=FRICTION_LOSS,
            armature=ARMATURE,
        )
        if centre:
            joint.axis = np.asarray(home, float)
        body.add_geom(
            name=f"{name}/{_cubie_name(home)}/box",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=mesh,
            mass=cubie_mass,
            rgba=[*PLASTIC, 1],
            friction=[FRICTION, 0.005, 0.0001],
            condim=4,
            solref=list(CUBIE_SOLREF),
            contype=CUBIE_CONTYPE,
            conaffinity=CUBIE_CONAFFINITY,
        )
        for direction in _outward(home):
            face = _face_of(direction)
            normal = np.asarray(direction, float)
            size = np.where(normal != 0, 0.0002, half * 0.82)
            body.add_geom(
                name=f"{name}/{_cubie_name(home)}/{face}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=size,
                pos=normal * (half + 0.0002),
                rgba=[*COLOURS[face], 1],
                contype=0,
                conaffinity=0,
                mass=0,
                group=1,
            )
    return core


def set_layer_turned(model: mujoco.MjModel, data: mujoco.MjData, cube: PuzzleCube, face: str, angle: float) -> None:
    """Turn `face`'s layer by `angle` (rad, about its outward axis) by setting its cubies' joints:
    a state, not a motion (setting up a scrambled cube, or a layer knocked out of line)."""
    axis = np.asarray(AXES[face], float)
    for cubie, rotation in zip(cube.cubies, cube.relative_rotations(data)):
        if (rotation @ np.asarray(cubie.home)) @ axis < 0.5:
            continue
        address = model.jnt_qposadr[cubie.joint]
        if model.jnt_type[cubie.joint] == mujoco.mjtJoint.mjJNT_HINGE:
            data.qpos[address] += angle * (axis @ np.asarray(cubie.home))
        else:
            turn = np.zeros(4)
            mujoco.mju_axisAngle2Quat(turn, axis, angle)
            mujoco.mju_mulQuat(data.qpos[address : address + 4], turn, data.qpos[address : address + 4].copy())
    mujoco.mj_kinematics(model, data)


@dataclass(frozen=True)
class CubeReading:
    """What the cubies' poses say: the facelets (each cubie snapped to its nearest quarter
    position), how far each face layer is from a quarter position, and the worst cubie."""

    facelets: str
    layer_deg: dict[str, float]  # signed, about each face's outward axis, its farthest cubie's
    worst_cubie_deg: float  # the largest rotation of any cubie from its nearest quarter pose
    tolerance_deg: float

    @property
    def aligned(self) -> bool:
        return self.worst_cubie_deg <= self.tolerance_deg

    @property
    def misaligned_layers(self) -> list[str]:
        return [f for f, a in self.layer_deg.items() if abs(a) > self.tolerance_deg]


def _snap(rotation: np.ndarray) -> np.ndarray:
    """The nearest rotation with entries in {−1, 0, 1}."""
    best: np.ndarray | None = None
    best_trace = -np.inf
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            candidate = np.zeros((3, 3))
            for row, (col, sign) in enumerate(zip(perm, signs)):
                candidate[row, col] = sign
            if np.linalg.det(candidate) > 0 and np.trace(candidate.T @ rotation) > best_trace:
                best, best_trace = candidate, np.trace(candidate.T @ rotation)
    if best is None:  # every comparison false: a NaN in the rotation
        raise ValueError(f"cannot snap a rotation that is not finite: {rotation.tolist()}")
    return best


def _rotation_vector(rotation: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation).ravel())
    vector = np.zeros(3)
    mujoco.mju_quat2Vel(vector, quat, 1.0)
    return vector


def read_state(
    model: mujoco.MjModel, data: mujoco.MjData, cube: PuzzleCube, tolerance_deg: float = ALIGNED_DEG
) -> CubeReading:
    """The cube's facelets and alignment, from the cubies' poses relative to the core."""
    facelets = ["?"] * 54
    residuals = {}
    for cubie in cube.cubies:
        rotation = cube.relative_rotation(data, cubie)
        snapped = _snap(rotation)
        residuals[cubie.name] = (_rotation_vector(rotation @ snapped.T), snapped @ np.asarray(cubie.home))
        position = np.rint(snapped @ np.asarray(cubie.home)).astype(int)
        for face in cubie.stickers:
            direction = np.rint(snapped @ np.asarray(AXES[face])).astype(int)
            facelets[facelet_index(_face_of(direction), position)] = face
    layer_deg = {}
    for face in FACES:
        axis = np.asarray(AXES[face], float)
        turns = [float(vector @ axis) for vector, position in residuals.values() if position @ axis > 0.5]
        layer_deg[face] = float(np.degrees(max(turns, key=abs)))  # the farthest cubie: a layer at 45° has
        # cubies at ±45°, which would average to 0
    worst = max(float(np.degrees(np.linalg.norm(v))) for v, _ in residuals.values())
    return CubeReading("".join(facelets), layer_deg, worst, tolerance_deg)
