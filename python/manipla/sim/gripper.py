"""A parallel-jaw gripper with actuated fingers that holds by friction, for MuJoCo.

Two fingers slide along the tool's x axis, one each side of the tool's z
axis, each a box (the cell's jaw width across, its finger length along z,
twice its finger radius thick) on a slide joint driven by a force motor: a
grip is a force, not a position, as on a real electric gripper with current
control. Each finger has a position sensor (its slide, 0 = fully open) and
the motor's force is read back (actuatorfrc), so a controller sees the gap
between the fingers and the force it grips with, and notices a grip that
closes on nothing (gap at its minimum) or one that slips.

The geometry is the planner's (rubik.check): fingers run from the tool
origin along +z for `finger_length`; open, a finger's inner face is
`open_half_gap` from the tool axis.

Grip contact: MuJoCo's friction is soft — under a steady load a grasped
object creeps at a speed set by the contact's damping and impedance. With
the default contact a 90 g cube hung from one layer slid out of a 20 N grip
in two seconds; with a damped but soft pad it climbed into the hand by
4 mm in two seconds, gravity or not (a discretisation effect: it goes at a
quarter of the time step). So a finger touches what it grips through
explicit contact pairs (`grip`) of their own: heavily damped (PAD_SOLREF)
and hard (PAD_SOLIMP, impedance 0.99–0.999), which holds a hanging cube to
0.05 mm in two seconds while the rest of the scene keeps its contact model.
(Elliptic friction cones with a high impratio, MuJoCo's usual cure, also
stop the creep, but made every contact in the cube stick and the layers
jam.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

SIDES = (1, -1)
# solref with negative entries: stiffness (1/s²) and damping (1/s) of the reference acceleration −b·v − k·r;
# b·dt must stay below about 2 (it is 2 at the 1 ms step, which is why a 2 ms step is unstable)
PAD_SOLREF = (-2e4, -2000.0)  # a stiff, heavily damped pad (see above)
PAD_SOLIMP = (0.99, 0.999, 0.0005, 0.5, 2.0)  # a hard pad (see above)
STOP_SOLREF = (-1e5, -1000.0)  # the fingers' end stops and coupling (the default let a
# 20 N grip overrun them by 7 mm)
# Collision bits: fingers collide with ordinary geoms (bit 1) and each other (bit 2); what they grip
# has its own bits and meets them only through `grip` pairs.
FINGER_CONTYPE, FINGER_CONAFFINITY = 2, 3
# The tactile array: one row of taxels along each pad's centre line, from the palm to the fingertip.
TAXEL_PITCH = 0.001  # m between taxels (high-density tactile skins have 1–2 mm)
TAXEL_REACH = 0.0002  # m: a taxel is pressed where a surface lies within this of the pad (or into it)


@dataclass(frozen=True)
class Fingers:
    """Finger geometry and limits (m, N)."""

    jaw_width: float = 0.015
    finger_length: float = 0.045
    finger_radius: float = 0.005
    open_half_gap: float = 0.0365  # inner face of an open finger from the tool axis (cube half + opening)
    stroke: float = 0.02  # how far each finger can close from open
    max_force: float = 40.0  # per finger
    friction: float = 1.0  # rubber pad on plastic
    mass: float = 0.05  # per finger
    damping: float = 750.0  # N·s/m per finger: what sets its speed, 27 mm/s at 20 N (electric
    # parallel grippers close at 20–150 mm/s)

    def __post_init__(self):
        for name in (
            "jaw_width",
            "finger_length",
            "finger_radius",
            "open_half_gap",
            "stroke",
            "max_force",
            "friction",
            "mass",
            "damping",
        ):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 < value < np.inf):
                raise ValueError(f"fingers.{name}: must be a positive number, got {value!r}")
        if self.stroke > self.open_half_gap:
            raise ValueError(
                f"fingers.stroke: {self.stroke} m would close past the tool axis (open half-gap {self.open_half_gap} m)"
            )


def add_fingers(
    spec: mujoco.MjSpec,
    body: mujoco.MjsBody,
    prefix: str,
    tool_pos=(0.0, 0.0, 0.0),
    tool_quat=(1.0, 0.0, 0.0, 0.0),
    fingers: Fingers = Fingers(),
) -> None:
    """Fingers on `body` at its tool frame (pos, quat in the body's frame), with motors and sensors
    named `<prefix>finger+` and `<prefix>finger-`."""
    tool = body.add_body(name=f"{prefix}fingers", pos=list(tool_pos), quat=list(tool_quat))
    for side in SIDES:
        name = f"{prefix}finger{'+' if side > 0 else '-'}"
        finger = tool.add_body(name=name, pos=[side * (fingers.open_half_gap + fingers.finger_radius), 0, 0])
        finger.add_joint(
            name=name,
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[-side, 0, 0],
            range=[0, fingers.stroke],
            damping=fingers.damping,
            armature=0.01,
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            solref_limit=list(STOP_SOLREF),
        )
        finger.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[fingers.finger_radius, fingers.jaw_width / 2, fingers.finger_length / 2],
            pos=[0, 0, fingers.finger_length / 2],
            mass=fingers.mass,
            condim=4,
            friction=[fingers.friction, 0.005, 0.0001],
            rgba=[0.2, 0.2, 0.25, 1],
            contype=FINGER_CONTYPE,
            conaffinity=FINGER_CONAFFINITY,
        )
        spec.add_actuator(
            name=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            target=name,
            ctrlrange=[-fingers.max_force, fingers.max_force],
            ctrllimited=True,
        )
        spec.add_sensor(
            name=f"{name}/position",
            type=mujoco.mjtSensor.mjSENS_JOINTPOS,
            objtype=mujoco.mjtObj.mjOBJ_JOINT,
            objname=name,
        )
        spec.add_sensor(
            name=f"{name}/force",
            type=mujoco.mjtSensor.mjSENS_ACTUATORFRC,
            objtype=mujoco.mjtObj.mjOBJ_ACTUATOR,
            objname=name,
        )
    # The two fingers are geared together (rack and pinion, as on most parallel grippers): they close
    # symmetrically about the tool axis, so a grip centres what it holds.
    spec.add_equality(
        name=f"{prefix}fingers/coupling",
        type=mujoco.mjtEq.mjEQ_JOINT,
        objtype=mujoco.mjtObj.mjOBJ_JOINT,
        name1=f"{prefix}finger+",
        name2=f"{prefix}finger-",
        data=[0, 1] + [0] * 10,
        solref=list(STOP_SOLREF),
    )


def grip(spec: mujoco.MjSpec, prefix: str, geoms: list[str], fingers: Fingers = Fingers()) -> None:
    """Let the fingers `<prefix>finger±` touch `geoms` (which must not collide with fingers by their
    bits) through contact pairs with the pad's damping and friction."""
    for side in SIDES:
        finger = f"{prefix}finger{'+' if side > 0 else '-'}"
        for geom in geoms:
            spec.add_pair(
                geomname1=finger,
                geomname2=geom,
                condim=4,
                solref=list(PAD_SOLREF),
                solimp=list(PAD_SOLIMP),
                friction=[fingers.friction, fingers.friction, 0.005, 0.0001, 0.0001],
            )


@dataclass(frozen=True)
class GripperState:
    gap: float  # m between the fingers' inner faces
    force: float  # N, the mean closing force of the two motors
    closed_on_nothing: bool
    slip: float = 0.0  # m the gripped surface has moved along the jaws since the grip took hold


@dataclass(frozen=True)
class TactileFrame:
    """One reading of the two pads' taxel rows: which taxels are pressed (per finger, palm to tip)."""

    pressed: tuple[np.ndarray, np.ndarray]
    pitch: float

    def _firsts(self) -> list[float] | None:
        """Per pad, m from the palm to its first pressed taxel's centre; None unless both touch."""
        if not all(row.any() for row in self.pressed):
            return None
        return [(int(np.argmax(row)) + 0.5) * self.pitch for row in self.pressed]

    @property
    def edge(self) -> float | None:
        """m from the palm (along the tool's z) to where the contact begins on the pad that feels it
        first: where the gripped face begins, even when the face sits tilted between the jaws (then
        one pad feels it from near the palm, the other only towards the tip); None unless both pads
        touch something."""
        firsts = self._firsts()
        return None if firsts is None else min(firsts)

    @property
    def spread(self) -> float | None:
        """m between where the two pads' contact begins: near 0 for a face square in the jaws,
        centimetres for one tilted between them; None unless both pads touch something."""
        firsts = self._firsts()
        return None if firsts is None else max(firsts) - min(firsts)


class Gripper:
    """Commands and readings of one gripper's fingers in a compiled model.

    Besides the gap and force, each jaw has a tactile pad (the seed's robot
    has tactile sensors in its jaws): `feel` reads its row of taxels (where
    the contact begins tells how deep the hand holds what it grips), and
    `slip` is what such a pad reports about slip: how far the surface it
    touches has moved across it. When a
    grip takes hold (both jaws touching), the pad notes where the bodies it
    touches sit in its frame; `slip` is then the largest displacement of
    those bodies across the pad (the squeeze direction left out, since
    squeezing is not slipping), until the fingers open or close anew.
    """

    def __init__(self, model: mujoco.MjModel, prefix: str, fingers: Fingers = Fingers()):
        self.fingers = fingers
        names = [f"{prefix}finger{'+' if s > 0 else '-'}" for s in SIDES]
        self._actuators = [model.actuator(n).id for n in names]
        self._position = [int(model.sensor_adr[model.sensor(f"{n}/position").id]) for n in names]
        self._force = [int(model.sensor_adr[model.sensor(f"{n}/force").id]) for n in names]
        self._geoms = np.array([model.geom(n).id for n in names])
        self._bodies = [int(model.geom_bodyid[g]) for g in self._geoms]
        self._body_of_geom = np.asarray(model.geom_bodyid)
        # (finger, its touched bodies, their positions in the finger frame)
        self._anchor: list[tuple[int, np.ndarray, np.ndarray]] | None = None
        self._closing = False

    @property
    def closing(self) -> bool:
        """Whether the last order was to close (the fingers squeeze, or hold, something)."""
        return self._closing

    def close(self, data: mujoco.MjData, force: float) -> None:
        """Squeeze with `force` N per finger (up to the limit)."""
        if not 0 < force <= self.fingers.max_force:
            raise ValueError(f"grip force: {force} N is not in (0, {self.fingers.max_force}] N")
        data.ctrl[self._actuators] = force
        self._anchor, self._closing = None, True

    def open(self, data: mujoco.MjData, force: float = 5.0) -> None:
        data.ctrl[self._actuators] = -force
        self._anchor, self._closing = None, False

    def read(self, data: mujoco.MjData) -> GripperState:
        readings = data.sensordata.tolist()
        closed = [readings[a] for a in self._position]
        gap = 2 * self.fingers.open_half_gap - sum(closed)
        force = sum(readings[a] for a in self._force) / len(self._force)
        return GripperState(gap, force, all(c > self.fingers.stroke - 1e-4 for c in closed), self._slip(data))

    def feel(self, model: mujoco.MjModel, data: mujoco.MjData) -> TactileFrame:
        """The pads' taxel rows now. A taxel is pressed when a surface lies within TAXEL_REACH of
        the pad at its place (sensed by a short ray across the pad from inside the finger, so the
        finger itself is never seen); about 1 ms for both pads, so a controller reads it at a tactile
        frame rate, not every period."""
        f = self.fingers
        heights = np.arange(TAXEL_PITCH / 2, f.finger_length, TAXEL_PITCH)
        inset = min(0.001, f.finger_radius)
        geom = np.zeros(1, np.int32)
        rows = []
        for k, side in enumerate(SIDES):
            body = self._bodies[k]
            rot, origin = data.xmat[body].reshape(3, 3), data.xpos[body]
            inward = rot @ np.array([-side, 0.0, 0.0])
            if not np.linalg.norm(inward) > 0.5:  # MuJoCo would end the process on a null ray
                raise ValueError("feel: the data has no body poses yet (run mj_forward or a step first)")
            starts = (
                origin
                + (np.array([-side * (f.finger_radius - inset), 0.0, 0.0]) + np.outer(heights, [0, 0, 1])) @ rot.T
            )
            rows.append(
                np.array(
                    [
                        0.0 <= mujoco.mj_ray(model, data, start, inward, None, 1, body, geom) <= inset + TAXEL_REACH
                        for start in starts
                    ]
                )
            )
        return TactileFrame((rows[0], rows[1]), TAXEL_PITCH)

    def _slip(self, data: mujoco.MjData) -> float:
        if not self._closing:
            return 0.0
        if self._anchor is None:
            touched = self._touched(data)
            if not all(touched):
                return 0.0
            self._anchor = [
                (
                    k,
                    np.array(sorted(bodies), int),
                    np.array([self._in_finger(data, k, body) for body in sorted(bodies)]).reshape(-1, 3),
                )
                for k, bodies in enumerate(touched)
            ]
        moved = 0.0
        for k, bodies, where in self._anchor:
            # every touched body at once: (p − o)ᵀR is Rᵀ(p − o) row by row, as _in_finger takes it
            frame = self._bodies[k]
            now = np.vecmat(data.xpos[bodies] - data.xpos[frame], data.xmat[frame].reshape(3, 3))
            for _, dy, dz in (now - where).tolist():
                moved = max(moved, math.sqrt(dy * dy + dz * dz))  # the norm across the squeeze (x)
        return moved

    def _touched(self, data: mujoco.MjData) -> list[set[int]]:
        """Per finger, the bodies its jaw touches now."""
        n = data.ncon
        pairs = np.stack([data.contact.geom1[:n], data.contact.geom2[:n]], axis=1) if n else np.zeros((0, 2), int)
        out = []
        for geom in self._geoms:
            rows = pairs[(pairs == geom).any(axis=1)]
            other = np.where(rows[:, 0] == geom, rows[:, 1], rows[:, 0])
            out.append({int(self._body_of_geom[g]) for g in other})
        return out

    def _in_finger(self, data: mujoco.MjData, finger: int, body: int) -> np.ndarray:
        frame = self._bodies[finger]
        return data.xmat[frame].reshape(3, 3).T @ (data.xpos[body] - data.xpos[frame])
