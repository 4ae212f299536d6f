"""Joint states and wrenches as ROS 2 messages (CDR), for MCAP files that ROS tools read.

rosbag2 stores MCAP, and Foxglove shows ROS 2 messages in its panels (Plot,
Raw Messages, the 3D panel's joint states), so the export writes these two
kinds of message under their standard definitions: `sensor_msgs/msg/JointState`
and `geometry_msgs/msg/WrenchStamped`. A schema is the message's definition
followed by those of the types it uses, in the `ros2msg` format of rosbag2's
MCAP storage; a message is its fields in CDR (little-endian, with its
4-byte encapsulation header), each aligned to its own size counted from
after the header.
"""

from __future__ import annotations

import struct

SEPARATOR = "=" * 80
_TIME = "int32 sec\nuint32 nanosec\n"
_HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
_VECTOR3 = "float64 x\nfloat64 y\nfloat64 z\n"


def _schema(definition: str, uses: list[tuple[str, str]]) -> bytes:
    parts = [definition] + [f"{SEPARATOR}\nMSG: {name}\n{text}" for name, text in uses]
    return "\n".join(parts).encode()


JOINT_STATE = (
    "sensor_msgs/msg/JointState",
    _schema(
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        [("std_msgs/Header", _HEADER), ("builtin_interfaces/Time", _TIME)],
    ),
)
WRENCH_STAMPED = (
    "geometry_msgs/msg/WrenchStamped",
    _schema(
        "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n",
        [
            ("std_msgs/Header", _HEADER),
            ("builtin_interfaces/Time", _TIME),
            ("geometry_msgs/Wrench", "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n"),
            ("geometry_msgs/Vector3", _VECTOR3),
        ],
    ),
)


class _Cdr:
    """Little-endian CDR, aligned from the start of the body (after the encapsulation header)."""

    def __init__(self):
        self.body = bytearray()

    def _put(self, fmt: str, *values) -> None:
        size = struct.calcsize("<" + fmt.lstrip("0123456789"))
        self.body += b"\0" * (-len(self.body) % size)
        self.body += struct.pack("<" + fmt, *values)

    def time(self, stamp_ns: int) -> None:
        self._put("i", stamp_ns // 10**9)
        self._put("I", stamp_ns % 10**9)

    def string(self, text: str) -> None:
        data = text.encode() + b"\0"
        self._put("I", len(data))
        self.body += data

    def strings(self, texts: list[str]) -> None:
        self._put("I", len(texts))
        for text in texts:
            self.string(text)

    def doubles(self, values: list[float]) -> None:
        self._put("I", len(values))
        if values:
            self._put(f"{len(values)}d", *values)

    def double(self, value: float) -> None:
        self._put("d", value)

    def message(self) -> bytes:
        return b"\x00\x01\x00\x00" + bytes(self.body)  # CDR_LE, no options


def joint_state(stamp_ns: int, frame: str, names: list[str], position: list[float], velocity: list[float]) -> bytes:
    cdr = _Cdr()
    cdr.time(stamp_ns)
    cdr.string(frame)
    cdr.strings(names)
    cdr.doubles(position)
    cdr.doubles(velocity)
    cdr.doubles([])  # effort: the EDP does not report it
    return cdr.message()


def wrench_stamped(stamp_ns: int, frame: str, force: list[float], torque: list[float]) -> bytes:
    cdr = _Cdr()
    cdr.time(stamp_ns)
    cdr.string(frame)
    for value in (*force, *torque):
        cdr.double(value)
    return cdr.message()
