"""Typed messages and their one codec (MessagePack through msgspec).

Every message travels in an Envelope that carries the sender, the topic, a
sequence number, a timestamp and the sender's session; the body is one of the
registered message types, tagged by class name, so a receiver decodes it to
the right type or rejects it with a reason (never a crash).

Sequence numbers count per sender and per session: a session is a random
number an agent process draws when it starts (new_session), so a restarted
agent counts from 1 again under a new session and is never taken for a
replay of its former self. In-process the session is 0 — one System's
agents and bus start and end together — and an envelope leaves a 0 session
out, so an in-process run encodes exactly the bytes it did before sessions
existed (its logs stay byte for byte the same, and old logs replay).
"""

from __future__ import annotations

import secrets
from functools import lru_cache
from typing import Union

import msgspec

from ..core import InputError


class Message(msgspec.Struct, tag=True, frozen=True):
    """Base of every message body; subclasses register themselves.

    A subclass is frozen like its base at run time; it says frozen=True again for the type
    checker, which does not carry a Struct's options down to subclasses."""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        _REGISTRY[cls.__name__] = cls
        _decoder.cache_clear()


class Envelope(msgspec.Struct, frozen=True, omit_defaults=True):
    sender: str
    topic: str
    seq: int
    stamp: float  # seconds of the system clock (simulation time in-process)
    body: msgspec.Raw
    session: int = 0  # the sender process's session (0: in-process)


class MessageError(InputError):
    """A message that cannot be accepted: malformed, unknown type, stale."""


_REGISTRY: dict[str, type[Message]] = {}
_envelope_decoder = msgspec.msgpack.Decoder(Envelope)
_encoder = msgspec.msgpack.Encoder()


@lru_cache(maxsize=1)
def _decoder() -> msgspec.msgpack.Decoder:
    """A decoder for the union of every registered type (rebuilt on registration)."""
    types = tuple(_REGISTRY.values())
    return msgspec.msgpack.Decoder(Union[types] if len(types) > 1 else types[0])


def encode(sender: str, topic: str, seq: int, stamp: float, body: Message, session: int = 0) -> bytes:
    raw = msgspec.Raw(_encoder.encode(body))
    return _encoder.encode(Envelope(sender, topic, seq, stamp, raw, session))


def new_session() -> int:
    """A process's session: random, never 0 (in-process), within msgpack's signed 64 bits."""
    return secrets.randbelow(2**63 - 1) + 1


def decode(data: bytes) -> tuple[Envelope, Message]:
    """(envelope, body), or MessageError naming what is wrong."""
    try:
        envelope = _envelope_decoder.decode(data)
    except (msgspec.DecodeError, msgspec.ValidationError) as exc:
        raise MessageError(f"malformed envelope: {exc}") from None
    try:
        body = _decoder().decode(envelope.body)
    except msgspec.ValidationError as exc:
        raise MessageError(f"bad body from {envelope.sender} on {envelope.topic}: {exc}") from None
    except msgspec.DecodeError as exc:
        raise MessageError(f"malformed body from {envelope.sender} on {envelope.topic}: {exc}") from None
    return envelope, body


# --- the messages the roles exchange ----------------------------------------


class Heartbeat(Message, frozen=True):
    """Anyone → watchers and the UI: alive, in this lifecycle state, running this behaviour."""

    state: str
    behaviour: str = ""


class JointTarget(Message, frozen=True):
    """ECP → EDP: desired joint positions (rad) for the next period, with the reference's velocity
    (rad/s) and acceleration (rad/s²) as feed-forward when the ECP follows a trajectory."""

    q: list[float]
    qd: list[float] = []
    qdd: list[float] = []


class JointState(Message, frozen=True):
    """EDP → ECP/MP: measured joint positions and velocities."""

    q: list[float]
    qd: list[float]


class Wrench(Message, frozen=True):
    """VSP → ECP: force (N) and torque (N·m) in the tool frame."""

    force: list[float]
    torque: list[float]


class Image(Message, frozen=True):
    """Camera VSP → anyone: one frame, rows top to bottom, ``encoding`` "rgb8" (3 bytes a pixel).

    The pixels travel in the message, not as a path to a file: a file would
    tie the reader to the VSP's host and race with the writer, while a frame
    is at most the offscreen buffer (640×480×3 = 0.9 MB), which Zenoh
    fragments on its own and the in-process bus passes by reference. The run
    log keeps only the size of such large bodies (see RunLog)."""

    width: int
    height: int
    encoding: str
    data: bytes
    camera: str = ""


class Command(Message, frozen=True):
    """MP → ECP, UI → MP: start a named task with arguments."""

    name: str
    args: dict[str, float] = {}


class Report(Message, frozen=True):
    """Anyone → MP/UI: a task finished, failed or was interrupted; `values` carries what it
    measured (named with their units, e.g. "peak_force_N")."""

    name: str
    status: str
    detail: str = ""
    values: dict[str, float] = {}


class ForceTask(Message, frozen=True):
    """ECP → EDP: push along one task-frame axis of the current tool pose with a force (N);
    the other five axes hold the pose."""

    axis: int
    force: float


class SkillOrder(Message, frozen=True):
    """MP → ECP: carry out step `step` of a skill plan, with what that skill needs.

    path: joint waypoints (rad) for a motion (Reach, Transfer, Turn);
    grip_force: N per finger to close with (Grasp); compliant: the task-frame
    axes (of x, y, z, rx, ry, rz; the tool frame) that yield with zero force
    while the others hold (Hold); contact_edge: m from the palm along the tool's z where the
    pads' tactile contact should begin once the grasp holds, as planned (Grasp; 0: not checked);
    timeout: s before the ECP gives up."""

    step: int
    skill: str
    path: list[list[float]] = []
    grip_force: float = 0.0
    compliant: list[str] = []
    timeout: float = 10.0
    contact_edge: float = 0.0


class CubeSeen(Message, frozen=True):
    """Cube camera VSP → MP: what Localize read when asked (`request`, the asker's number):
    `status` "ok" (a legal state, every sticker confident) or why not (low_confidence, invalid,
    not_found) with `reason`; the facelets (URFDLB, as the cube stands; "" when not found), the
    cube's centre (m, world; [] when not found), the smallest sticker margin (ΔE) and how many
    looks it took."""

    request: int
    status: str
    reason: str = ""
    facelets: str = ""
    position: list[float] = []
    min_margin: float = 0.0
    looks: int = 1


class GripOrder(Message, frozen=True):
    """ECP → EDP: close the fingers with `force` N each (positive), or open them (negative)."""

    force: float


class ComplianceOrder(Message, frozen=True):
    """ECP → EDP: from the current tool pose, yield with zero force along `axes` (of x, y, z, rx,
    ry, rz, tool frame) and hold the others; no axes: hold the current joints (position control)."""

    axes: list[str] = []


class EffectorState(Message, frozen=True):
    """EDP → ECP: joints (rad, rad/s), the wrist wrench ([F; τ], N and N·m, tool frame; see
    sim.sensors) and the gripper: the gap between the fingers (m), their closing force (N),
    whether they closed on nothing, and the jaws' tactile slip since the grip took hold (m);
    `contact_edge`: m from the palm along the tool's z to where the pads' contact begins, and
    `contact_spread`: m between where it begins on the one pad and on the other (a face tilted
    between the jaws), in the tactile frame taken at `tactile_time` (s, the system clock; None and
    -1 while nothing is held)."""

    q: list[float]
    qd: list[float]
    gap: float
    grip_force: float
    closed_on_nothing: bool
    slip: float = 0.0
    wrench: list[float] = []
    contact_edge: float | None = None
    contact_spread: float | None = None
    tactile_time: float = -1.0


class ToolShift(Message, frozen=True):
    """ECP → EDP: move the tool by `shift` (m, x y z of the tool frame) and hold it there
    (task-frame position control on all six axes), as a re-grasp's correction."""

    shift: list[float]
