"""The control strategy a skill runs: position, or position–force in a task frame.

Position–force follows the Task Frame Formalism (Bruyninckx & De Schutter,
1996): a task frame is named, and each of its six directions (x, y, z
translations, then rotations) is controlled either in position/velocity or
in force/torque, with a set-point.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

DIRECTIONS = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class ControlMode:
    kind: str  # "position" or "position-force"
    task_frame: str | None = None
    axes: tuple[tuple[str, str, float], ...] = ()  # (direction, "position"|"velocity"|"force", set-point)

    def __post_init__(self):
        if self.kind not in ("position", "position-force"):
            raise ValueError(f"unknown control kind {self.kind!r}")
        for direction, mode, _ in self.axes:
            if direction not in DIRECTIONS or mode not in ("position", "velocity", "force"):
                raise ValueError(f"bad task-frame axis spec {direction}/{mode}")

    def to_dict(self) -> dict:
        return asdict(self)


def position() -> ControlMode:
    return ControlMode("position")


def position_force(task_frame: str, **axes: tuple[str, float]) -> ControlMode:
    """A TFF specification, e.g. position_force("cube", z=("force", 0.0), rz=("velocity", 1.0));
    directions not named are held in position."""
    unknown = set(axes) - set(DIRECTIONS)
    if unknown:
        raise ValueError(f"unknown task-frame direction(s) {sorted(unknown)}; use {', '.join(DIRECTIONS)}")
    spec = tuple((d, *axes.get(d, ("position", 0.0))) for d in DIRECTIONS)
    return ControlMode("position-force", task_frame, spec)
