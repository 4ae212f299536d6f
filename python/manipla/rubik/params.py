"""Each Rubik skill's parameters as a typed, frozen struct.

The planner makes them, the symbolic replay, the checker, the executive and
the viewer read them; only the plan file holds them as JSON objects, with
the keys below (``to_dict`` writes them, ``params_from_dict`` reads them:
the file's JSON is the same as when the parameters were dicts).

- Localize: ``camera``, ``cube_position_m`` (m, world: where the plan expects the cube's centre)
- Reach: ``grasp`` (a grasp ``{face, roll, depth}``, or null: the arm goes home)
- Grasp: ``grasp``
- Release: nothing
- Turn: ``face``, ``quarters`` (about the face's outward normal), ``move`` (the face turn, as its token)
- Hold: ``face`` (the face the partner turns)
- Transfer: ``orientation`` (index into ROTATIONS), ``place`` (``"stand"`` or ``"hands"``)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from manipla.cube import Move
from manipla.skills import RawParams, SkillParams

from .grasps import Grasp


def grasp_to_dict(grasp: Grasp) -> dict[str, Any]:
    return {"face": grasp.face, "roll": grasp.roll, "depth": grasp.depth}


def grasp_from_dict(values: Mapping[str, Any] | Grasp) -> Grasp:
    return values if isinstance(values, Grasp) else Grasp(values["face"], values["roll"], values["depth"])


@dataclass(frozen=True)
class LocalizeParams:
    REQUIRED: ClassVar[tuple[str, ...]] = ()

    camera: str | None = "fixed"
    cube_position_m: tuple[float, float, float] | None = None  # None: the plan does not say (the cell's stand)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.camera is not None:
            out["camera"] = self.camera
        if self.cube_position_m is not None:
            out["cube_position_m"] = list(self.cube_position_m)
        return out

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> LocalizeParams:
        position = values.get("cube_position_m")
        return cls(values.get("camera"), None if position is None else tuple(position))


@dataclass(frozen=True)
class ReachParams:
    REQUIRED: ClassVar[tuple[str, ...]] = ("grasp",)

    grasp: Grasp | None  # None: the arm goes home

    def to_dict(self) -> dict[str, Any]:
        return {"grasp": None if self.grasp is None else grasp_to_dict(self.grasp)}

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> ReachParams:
        g = values["grasp"]
        return cls(None if g is None else grasp_from_dict(g))


@dataclass(frozen=True)
class GraspParams:
    REQUIRED: ClassVar[tuple[str, ...]] = ("grasp",)

    grasp: Grasp | None  # None only in a broken plan (the replay refuses it)

    def to_dict(self) -> dict[str, Any]:
        return {"grasp": None if self.grasp is None else grasp_to_dict(self.grasp)}

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> GraspParams:
        g = values["grasp"]
        return cls(None if g is None else grasp_from_dict(g))


@dataclass(frozen=True)
class ReleaseParams:
    REQUIRED: ClassVar[tuple[str, ...]] = ()

    def to_dict(self) -> dict[str, Any]:
        return {}

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> ReleaseParams:
        return cls()


@dataclass(frozen=True)
class TurnParams:
    REQUIRED: ClassVar[tuple[str, ...]] = ("face", "quarters")

    face: str
    quarters: int  # signed quarter turns about the face's outward normal
    move: Move | None = None  # the face turn the step makes (None: a plan that does not say)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"face": self.face, "quarters": self.quarters}
        if self.move is not None:
            out["move"] = str(self.move)
        return out

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> TurnParams:
        move = values.get("move")
        return cls(values["face"], int(values["quarters"]), None if move is None else Move(move))


@dataclass(frozen=True)
class HoldParams:
    REQUIRED: ClassVar[tuple[str, ...]] = ("face",)

    face: str

    def to_dict(self) -> dict[str, Any]:
        return {"face": self.face}

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> HoldParams:
        return cls(values["face"])


@dataclass(frozen=True)
class TransferParams:
    REQUIRED: ClassVar[tuple[str, ...]] = ("orientation", "place")

    orientation: int  # index into ROTATIONS: the cube's orientation at the end
    place: str  # "stand" or "hands"

    def to_dict(self) -> dict[str, Any]:
        return {"orientation": self.orientation, "place": self.place}

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> TransferParams:
        return cls(int(values["orientation"]), values["place"])


#: Each skill's parameter struct, by the skill's name.
PARAMS: dict[str, Any] = {
    "Localize": LocalizeParams,
    "Reach": ReachParams,
    "Grasp": GraspParams,
    "Release": ReleaseParams,
    "Turn": TurnParams,
    "Hold": HoldParams,
    "Transfer": TransferParams,
}


def params_from_dict(skill: str, values: Mapping[str, Any]) -> SkillParams:
    """A step's parameters as read from a plan file: the skill's struct, or, for a skill this domain
    does not know or parameters that lack one the skill needs, the values as they are (RawParams),
    which the replay then refuses with the reason, as it names a violated precondition."""
    kind = PARAMS.get(skill)
    if kind is None or any(k not in values for k in kind.REQUIRED):
        return RawParams(dict(values))
    out: SkillParams = kind.from_dict(values)
    return out
