"""A run log as an MCAP file, for Foxglove and the `mcap` library.

The rule, one MCAP message per log entry, in the log's order:

- a message whose envelope the log holds goes on a channel named by its
  topic (one channel per topic, sender and sender's session, both in its
  metadata: a restarted agent gets a channel of its own), as
  its decoded body in JSON under the JSON Schema msgspec derives from its
  class (schema `manipla.agents.<Class>`; a topic that carried several
  classes gets the union of them); the MCAP message's sequence is the
  envelope's, its publish time the envelope's stamp;
- every other entry — behaviour switches, lifecycle changes, notes,
  rejections, faults, lost and departed peers, overruns, drops, the system
  header, and a message whose body is not in the log (a camera frame over
  the payload limit) or does not decode — goes on `runlog/<kind>` as a
  `foxglove.Log` (level, a one-line message, the agent's name, the run
  log's name and the entry's line as file and line), which Foxglove's Log
  panel shows; its `entry` field holds the log entry verbatim, so nothing
  of it is lost.

Besides, in ROS 2's standard messages (CDR, schemas in rosbag2's
`ros2msg` format; see ros2_messages), which ROS tools and Foxglove's panels
read: every joint state (a `JointState` or an EDP's `EffectorState`) also
on `/<topic>/joint_states` as `sensor_msgs/msg/JointState` (joints named
joint1…jointN, frame the sender), and every wrench (a `Wrench`, or an
`EffectorState`'s wrist wrench) on `/<topic>/wrench` as
`geometry_msgs/msg/WrenchStamped` (frame `<sender>/tool`), stamped with the
envelope's stamp. And each joint state of an EDP whose robot the log's
system names, as the arm's link frames on `/tf` (`foxglove.FrameTransforms`:
world → `<edp>/base` → each body and the tool; mcap_transforms). Camera
frames the log holds whole (`agents run --mcap` keeps them; a run log by
default keeps only their size) also go on `/<topic>/image` as
`foxglove.RawImage`.

Log time is the entry's `t` (simulation seconds in-process, the host clock
over Zenoh) in nanoseconds.
"""

from __future__ import annotations

import base64
import json
import math
from collections import defaultdict
from pathlib import Path
from typing import BinaryIO, Callable, Union

import msgspec
from mcap.writer import CompressionType, Writer

from . import ros2_messages as ros2
from .mcap_transforms import FRAME_TRANSFORMS_SCHEMA, arms_of
from .messages import EffectorState, Image, JointState, MessageError, Wrench, decode
from .replay import _line
from .runlog import LogFile

EVENT_PREFIX = "runlog/"
LEVELS = {
    "fault": 4,
    "rejected": 3,
    "dropped": 3,
    "overrun": 3,
    "killed": 3,  # ERROR, WARNING; else INFO (2)
    "tick": 1,
    "recording": 1,
}  # DEBUG: the inputs' record
_time = {
    "type": "object",
    "title": "time",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
    },
}
RAW_IMAGE_SCHEMA = {
    "title": "foxglove.RawImage",
    "description": "A raw image",
    "type": "object",
    "properties": {
        "timestamp": {**_time, "description": "Timestamp of image"},
        "frame_id": {"type": "string", "description": "Frame of reference for the image"},
        "width": {"type": "integer", "minimum": 0},
        "height": {"type": "integer", "minimum": 0},
        "encoding": {"type": "string", "description": "Encoding of the raw image data"},
        "step": {"type": "integer", "minimum": 0, "description": "Byte length of a single row"},
        "data": {"type": "string", "contentEncoding": "base64", "description": "Raw image data"},
    },
}
LOG_SCHEMA = {
    "title": "foxglove.Log",
    "description": "A log message (a run log entry, verbatim in `entry`)",
    "type": "object",
    "properties": {
        "timestamp": {**_time, "description": "Timestamp of log message"},
        "level": {
            "title": "foxglove.LogLevel",
            "description": "Log level",
            "oneOf": [
                {"title": t, "const": i}
                for i, t in enumerate(("UNKNOWN", "DEBUG", "INFO", "WARNING", "ERROR", "FATAL"))
            ],
        },
        "message": {"type": "string", "description": "Log message"},
        "name": {"type": "string", "description": "Process or node name"},
        "file": {"type": "string", "description": "Filename (the run log's)"},
        "line": {"type": "integer", "minimum": 0, "description": "Line number in the file (the entry's)"},
        "entry": {"type": "object", "description": "The run log's entry, as the log holds it"},
    },
    "required": ["timestamp", "level", "message", "name", "file", "line"],
}


def _nanoseconds(seconds: float) -> int:
    return round(seconds * 1e9)


def _is_time(seconds: object) -> bool:
    """Whether MCAP can hold `seconds` as a time: unsigned 64-bit nanoseconds."""
    return (
        isinstance(seconds, (int, float))
        and not isinstance(seconds, bool)
        and math.isfinite(seconds)
        and 0 <= seconds < 2**63 / 1e9
    )


def _decoded(number: int, entry: dict) -> tuple[int, int, int, object] | None:
    """(session, seq, stamp ns, body) of a message entry that holds a decodable envelope, else None."""
    if entry["kind"] != "message" or "data" not in entry:
        return None
    try:
        envelope, body = decode(base64.b64decode(entry["data"], validate=True))
    except (MessageError, ValueError):
        return None
    if not (0 <= envelope.seq < 2**32 and _is_time(envelope.stamp)):
        raise ValueError(
            f"LOG line {number}: the envelope's seq {envelope.seq} or stamp {envelope.stamp} is "
            "outside what MCAP holds (a 32-bit sequence, a time ≥ 0)"
        )
    return envelope.session, envelope.seq, _nanoseconds(envelope.stamp), body


def _check(log: LogFile) -> None:
    """Refuse a damaged log or one that is not a run log: the export promises every entry."""
    if not log.entries:
        raise ValueError("LOG: not a run log (no line of it is a run log entry)")
    if log.problems:
        raise ValueError(f"LOG: {log.problems[0]}")
    for number, e in enumerate(log.entries, 1):  # no problems: entry n is line n
        if not _is_time(e["t"]):
            raise ValueError(f"LOG line {number}: t must be a time in seconds (≥ 0), got {e['t']!r}")
        if not isinstance(e["kind"], str):
            raise ValueError(f"LOG line {number}: kind must be a string, got {e['kind']!r}")
        if e["kind"] == "message" and not all(isinstance(e.get(k), str) for k in ("sender", "topic", "type")):
            raise ValueError(f"LOG line {number}: a message entry needs sender, topic and type")


def _schema(classes: list[type]) -> tuple[str, bytes]:
    """The JSON Schema of one message class (its definition at the top), or of their union."""
    names = [c.__name__ for c in classes]
    if len(classes) == 1:
        schema = msgspec.json.schema(classes[0])
        defs = schema.pop("$defs")
        schema = {**defs.pop(names[0]), **({"$defs": defs} if defs else {})}
    else:
        schema = msgspec.json.schema(Union[tuple(classes)])
    return "manipla.agents." + "|".join(names), json.dumps(schema).encode()


def _text(entry: dict) -> str:
    """The replay timeline's line for the entry; its fields as JSON for a kind (or a shape) it does not know."""
    try:
        text = _line(entry)
    except (KeyError, TypeError, AttributeError):
        text = None
    return text or f"{entry['kind']}: " + json.dumps({k: v for k, v in entry.items() if k not in ("t", "kind")})


def _log_message(entry: dict, t_ns: int, source: str, number: int) -> bytes:
    """A `foxglove.Log`; a message here is a camera frame's size (routine: INFO) or a body that
    does not decode (WARNING)."""
    text, level = _text(entry), LEVELS.get(entry["kind"], 2)
    if entry["kind"] == "message":
        undecodable = "data" in entry
        text += f" (body not exported: {'it does not decode' if undecodable else 'larger than the log keeps'})"
        level = 3 if undecodable else 2
    return json.dumps(
        {
            "timestamp": {"sec": t_ns // 10**9, "nsec": t_ns % 10**9},
            "level": level,
            "message": text,
            "name": entry.get("agent") or entry.get("sender") or ", ".join(entry.get("agents", [])),
            "file": source,
            "line": number,
            "entry": entry,
        }
    ).encode()


class _Channels:
    """Schemas and channels, registered when an entry first needs them."""

    def __init__(self, writer: Writer, classes: dict[str, list[type]]):
        self.writer, self.classes = writer, classes
        self.schema_ids: dict[str, int] = {}
        self.ids: dict[tuple, int] = {}
        self.described: dict[int, tuple[str, str]] = {}  # channel id → (topic, schema name)

    def _channel(
        self, key: tuple, topic: str, schema: Callable[[], tuple[str, bytes]], metadata: dict[str, str]
    ) -> int:
        if key not in self.ids:
            name, data = schema()
            if name not in self.schema_ids:
                self.schema_ids[name] = self.writer.register_schema(name, "jsonschema", data)
            self.ids[key] = self.writer.register_channel(topic, "json", self.schema_ids[name], metadata)
            self.described[self.ids[key]] = (topic, name)
        return self.ids[key]

    def of_message(self, topic: str, sender: str, session: int) -> int:
        return self._channel(
            ("message", topic, sender, session),
            topic,
            lambda: _schema(self.classes[topic]),
            {"sender": sender, "session": str(session)},
        )

    def of_ros(self, topic: str, sender: str, session: int, kind: tuple[str, bytes]) -> int:
        """The channel of a topic's messages in a ROS 2 standard message (CDR)."""
        suffix = "joint_states" if kind is ros2.JOINT_STATE else "wrench"
        key = ("ros", topic, sender, session, suffix)
        if key not in self.ids:
            name, text = kind
            if name not in self.schema_ids:
                self.schema_ids[name] = self.writer.register_schema(name, "ros2msg", text)
            self.ids[key] = self.writer.register_channel(
                f"/{topic}/{suffix}", "cdr", self.schema_ids[name], {"sender": sender, "session": str(session)}
            )
            self.described[self.ids[key]] = (f"/{topic}/{suffix}", name)
        return self.ids[key]

    def of_transforms(self) -> int:
        return self._channel(
            ("tf",), "/tf", lambda: ("foxglove.FrameTransforms", json.dumps(FRAME_TRANSFORMS_SCHEMA).encode()), {}
        )

    def of_image(self, topic: str, sender: str, session: int) -> int:
        return self._channel(
            ("image", topic, sender, session),
            f"/{topic}/image",
            lambda: ("foxglove.RawImage", json.dumps(RAW_IMAGE_SCHEMA).encode()),
            {"sender": sender, "session": str(session)},
        )

    def of_event(self, kind: str) -> int:
        return self._channel(
            ("event", kind),
            EVENT_PREFIX + kind,
            lambda: ("foxglove.Log", json.dumps(LOG_SCHEMA).encode()),
            {"kind": kind},
        )


def _classes(log: LogFile, decoded: list) -> dict[str, list[type]]:
    """The message classes each topic carried, in order of first appearance."""
    classes: dict[str, list[type]] = defaultdict(list)
    for number, (e, d) in enumerate(zip(log.entries, decoded), 1):
        if d is None:
            continue
        if e["topic"].startswith(EVENT_PREFIX):
            raise ValueError(
                f"LOG line {number}: topic {e['topic']!r} is in {EVENT_PREFIX}, where the export puts the log's events"
            )
        if type(d[-1]) not in classes[e["topic"]]:
            classes[e["topic"]].append(type(d[-1]))
    return classes


def write(log: LogFile, stream: BinaryIO, source: str = "") -> dict[str, tuple[str, int]]:
    """Every entry of `log` (read from the file named `source`) into `stream` as MCAP; returns
    topic → (schema name, messages)."""
    _check(log)
    decoded = [_decoded(n, e) for n, e in enumerate(log.entries, 1)]
    writer = Writer(stream, compression=CompressionType.ZSTD)
    writer.start(profile="", library="manipla")
    channels = _Channels(writer, _classes(log, decoded))
    arms = arms_of(next((e.get("spec") for e in log.entries if e["kind"] == "system"), None))
    counts: dict[tuple[str, str], int] = defaultdict(int)
    for number, (e, d) in enumerate(zip(log.entries, decoded), 1):
        t_ns = _nanoseconds(e["t"])
        if d is None:
            cid = channels.of_event(e["kind"])
            writer.add_message(cid, log_time=t_ns, data=_log_message(e, t_ns, source, number), publish_time=t_ns)
        else:
            session, seq, stamp_ns, body = d
            cid = channels.of_message(e["topic"], e["sender"], session)
            writer.add_message(cid, log_time=t_ns, data=msgspec.json.encode(body), publish_time=stamp_ns, sequence=seq)
            extra = (
                _as_ros2(channels, e, session, stamp_ns, body)
                + _frames(channels, arms, e, stamp_ns, body)
                + _image(channels, e, session, stamp_ns, body)
            )
            for ros_cid, data in extra:
                writer.add_message(ros_cid, log_time=t_ns, data=data, publish_time=stamp_ns, sequence=seq)
                counts[channels.described[ros_cid]] += 1
        counts[channels.described[cid]] += 1
    writer.finish()
    return {topic: (schema, n) for (topic, schema), n in counts.items()}


def export(log: LogFile, out: str | Path, source: str = "", argument: str = "-o") -> dict[str, tuple[str, int]]:
    """`write` into `out` atomically: a temporary file beside it, renamed once complete (an error
    names the command's `argument` that gave `out`)."""
    out = Path(out)
    part = out.with_name(f".{out.name}.part")
    try:
        with open(part, "wb") as stream:
            counts = write(log, stream, source)
        part.replace(out)
    except OSError as exc:
        part.unlink(missing_ok=True)
        raise ValueError(f"{argument}: cannot write {out}: {exc.strerror or exc}") from None
    except BaseException:
        part.unlink(missing_ok=True)
        raise
    return counts


def _as_ros2(channels: _Channels, entry: dict, session: int, stamp_ns: int, body) -> list[tuple[int, bytes]]:
    """(channel, CDR message) for each ROS 2 standard message the body also is: a joint state, a wrench."""
    out = []
    topic, sender = entry["topic"], entry["sender"]
    if isinstance(body, (JointState, EffectorState)) and len(body.qd) == len(body.q):
        names = [f"joint{i + 1}" for i in range(len(body.q))]
        out.append(
            (
                channels.of_ros(topic, sender, session, ros2.JOINT_STATE),
                ros2.joint_state(stamp_ns, sender, names, list(body.q), list(body.qd)),
            )
        )
    wrench = (
        list(body.force) + list(body.torque)
        if isinstance(body, Wrench)
        else list(body.wrench)
        if isinstance(body, EffectorState)
        else []
    )
    if len(wrench) == 6:
        out.append(
            (
                channels.of_ros(topic, sender, session, ros2.WRENCH_STAMPED),
                ros2.wrench_stamped(stamp_ns, f"{sender}/tool", wrench[:3], wrench[3:]),
            )
        )
    return out


def _frames(channels: _Channels, arms: dict, entry: dict, stamp_ns: int, body) -> list[tuple[int, bytes]]:
    """The sender's link frames at a joint state it published, if the system says which arm it drives."""
    arm = arms.get(entry["sender"])
    if arm is None or not isinstance(body, (JointState, EffectorState)):
        return []
    transforms = arm.transforms(body.q, stamp_ns)
    return [] if transforms is None else [(channels.of_transforms(), json.dumps({"transforms": transforms}).encode())]


def _image(channels: _Channels, entry: dict, session: int, stamp_ns: int, body) -> list[tuple[int, bytes]]:
    """A camera frame as a foxglove.RawImage (rows top to bottom, 3 bytes a pixel for rgb8)."""
    if not isinstance(body, Image) or body.encoding != "rgb8":
        return []
    message = {
        "timestamp": {"sec": stamp_ns // 10**9, "nsec": stamp_ns % 10**9},
        "frame_id": body.camera or entry["sender"],
        "width": body.width,
        "height": body.height,
        "encoding": "rgb8",
        "step": 3 * body.width,
        "data": base64.b64encode(body.data).decode("ascii"),
    }
    return [(channels.of_image(entry["topic"], entry["sender"], session), json.dumps(message).encode())]
