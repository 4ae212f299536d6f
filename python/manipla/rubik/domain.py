"""The Rubik cell as a skill domain: its symbolic state and seven skills.

State: whether the cube was localised, where it is (on the stand or in the
hands), its orientation in the world, each arm's grasp (in the cube frame)
or the grasp it has reached to, and the cube's facelets. The skills are the
seed's Localize, Reach, Grasp, Turn and Release, plus Transfer (an arm moving
the cube it holds alone: from the stand to the handling point, turning it in
the hand, back to the stand) and Hold (the compliant partner of a Turn).
Reach with no grasp sends the arm home. A Regrasp is Release → Reach → Grasp.

The preconditions are the physical rules, so replaying a plan on this state
is an independent check of the planner's bookkeeping: a turn needs its face
gripped one layer deep by one arm and the opposite face two layers deep by
the other; no release may leave the cube unheld away from the stand, or
held alone sideways by fewer layers than the cell asks (solo_hold_layers); two
grasps must fit side by side; nothing may grasp without reaching first.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from manipla.cube import Cube, Move
from manipla.skills import Skill

from .grasps import Grasp, compatible
from .orientation import NORMALS, OPPOSITE, ROTATIONS, quarter_rotation, rotation_index
from .params import (
    GraspParams,
    HoldParams,
    LocalizeParams,
    ReachParams,
    ReleaseParams,
    TransferParams,
    TurnParams,
)


@dataclass(frozen=True)
class CubeWorld:
    facelets: str
    orientation: int = 0  # index into ROTATIONS (^wR_o)
    place: str = "stand"  # "stand" or "hands"
    holds: tuple = (None, None)  # Grasp per arm, in the cube frame
    reached: tuple = (None, None)  # Grasp an arm is poised to make
    localized: bool = False
    cube_size: float = 0.057
    jaw_width: float = 0.015
    solo_hold_layers: int = 1  # layers an arm must grip to hold the cube alone

    @property
    def cube(self) -> Cube:
        return Cube.from_facelets(self.facelets)

    def with_hold(self, arm: int, grasp: Grasp | None) -> CubeWorld:
        holds = list(self.holds)
        holds[arm] = grasp
        return replace(self, holds=tuple(holds))

    def with_reach(self, arm: int, grasp: Grasp | None) -> CubeWorld:
        reached = list(self.reached)
        reached[arm] = grasp
        return replace(self, reached=tuple(reached))


def _localize_violations(s: CubeWorld, arm, p: LocalizeParams):
    return [] if s.place == "stand" else ["the camera localises the cube on its stand"]


def _reach_violations(s: CubeWorld, arm, p: ReachParams):
    out = []
    if not s.localized:
        out.append("the cube has not been localised")
    if s.holds[arm] is not None:
        out.append(f"arm {arm} still holds the cube ({s.holds[arm].name})")
    g = p.grasp
    if g is None:  # going home: nothing to fit
        return [r for r in out if "localised" not in r]
    other = s.holds[1 - arm]
    if other is not None and not compatible(g, other, s.cube_size, s.jaw_width):
        out.append(f"grasp {g.name} does not fit beside arm {1 - arm}'s {other.name}")
    if s.place == "stand" and g.face != _face_up(s):
        out.append(f"on the stand only the top face ({_face_up(s)}) can be grasped, not {g.face}")
    return out


def _grasp_violations(s: CubeWorld, arm, p: GraspParams):
    g = p.grasp
    if g is None:
        return ["a grasp needs a grasp frame"]
    if s.holds[arm] is not None:
        return [f"arm {arm} already holds the cube"]
    if s.reached[arm] != g:
        return [f"arm {arm} has not reached grasp {g.name} (it is at {s.reached[arm] and s.reached[arm].name})"]
    return []


def _release_violations(s: CubeWorld, arm, p: ReleaseParams):
    if s.holds[arm] is None:
        return [f"arm {arm} holds nothing"]
    other = s.holds[1 - arm]
    if s.place == "hands" and other is None:
        return ["releasing would drop the cube (no other grasp holds it)"]
    if s.place == "hands":
        return _solo_violations(s, other, s.orientation, f"releasing would leave arm {1 - arm}")
    return []


def _solo_violations(s: CubeWorld, grasp: Grasp, orientation: int, who: str) -> list[str]:
    """A grasp holding the cube alone sideways (approach and jaws horizontal
    in the world, so the weight turns the cube about the jaw line) must
    hold solo_hold_layers."""
    R = ROTATIONS[orientation]
    approach_z, jaw_z = (R @ NORMALS[grasp.face])[2], (R @ grasp.jaw_axis())[2]
    if grasp.depth >= s.solo_hold_layers or approach_z or jaw_z:
        return []
    return [
        f"{who} holding the cube alone sideways by {grasp.depth} layer ({grasp.name}); "
        f"the cell asks for {s.solo_hold_layers}"
    ]


def _transfer_violations(s: CubeWorld, arm, p: TransferParams):
    out = []
    if s.holds[arm] is None:
        out.append(f"arm {arm} holds nothing to transfer")
    if s.holds[1 - arm] is not None:
        out.append("both arms hold the cube; one must let go before it is moved")
    if p.place not in ("stand", "hands"):
        out.append(f"unknown place {p.place!r}")
    if p.place == "stand" and s.holds[arm] is not None:
        up = _face_up(replace(s, orientation=p.orientation))
        if s.holds[arm].face != up:
            out.append(f"placing on the stand needs the held face {s.holds[arm].face} on top (not {up})")
    if p.place == "hands" and s.holds[arm] is not None:
        out += _solo_violations(s, s.holds[arm], p.orientation, f"the transfer would leave arm {arm}")
    return out


def _turn_violations(s: CubeWorld, arm, p: TurnParams):
    face, quarters = p.face, p.quarters
    holder = _face_holder(s, face)
    out = []
    if None in s.holds:
        out.append("a turn needs both arms holding the cube")
    elif holder is None:
        out.append(
            f"no arm holds face {face} one layer deep with the opposite face {OPPOSITE[face]} "
            f"two layers deep (holds: {s.holds[0].name}, {s.holds[1].name}) — wrong layer count"
        )
    if quarters not in (-2, -1, 1, 2):
        out.append(f"a face turn is ±1 or ±2 quarters, not {quarters}")
    if s.place != "hands":
        out.append("the cube must be in the hands to be turned")
    return out


def _face_holder(s: CubeWorld, face: str) -> int | None:
    for arm in (0, 1):
        g, h = s.holds[arm], s.holds[1 - arm]
        if g and h and g.face == face and g.depth == 1 and h.face == OPPOSITE[face] and h.depth == 2:
            return arm
    return None


def _face_up(s: CubeWorld) -> str:
    R = ROTATIONS[s.orientation]
    return next(f for f, n in NORMALS.items() if np.array_equal(R @ n, [0, 0, 1]))


def _turn_effect(s: CubeWorld, arm, p: TurnParams) -> CubeWorld:
    face, quarters = p.face, p.quarters
    holder = _face_holder(s, face)
    if holder is None:  # _turn_violations refuses such a turn before its effect is taken
        raise ValueError(f"no arm holds face {face} to turn it")
    power = {-1: 1, -2: 2, 2: 2, 1: 3}[quarters]
    cube = Cube.from_facelets(s.facelets).apply((Move.of(face, power),))
    out = replace(s, facelets=cube.facelets).with_hold(holder, s.holds[holder].rolled(quarters))
    if arm != holder:
        R = ROTATIONS[s.orientation]
        out = replace(out, orientation=rotation_index(quarter_rotation(R @ NORMALS[face], -quarters) @ R))
    return out


SKILLS: dict[str, Skill] = {
    "Localize": Skill("Localize", LocalizeParams, _localize_violations, lambda s, a, p: replace(s, localized=True)),
    "Reach": Skill("Reach", ReachParams, _reach_violations, lambda s, a, p: s.with_reach(a, p.grasp)),
    "Grasp": Skill(
        "Grasp", GraspParams, _grasp_violations, lambda s, a, p: s.with_hold(a, p.grasp).with_reach(a, None)
    ),
    "Release": Skill("Release", ReleaseParams, _release_violations, lambda s, a, p: s.with_hold(a, None)),
    "Hold": Skill(
        "Hold", HoldParams, lambda s, a, p: [] if s.holds[a] else [f"arm {a} holds nothing"], lambda s, a, p: s
    ),
    "Transfer": Skill(
        "Transfer",
        TransferParams,
        _transfer_violations,
        lambda s, a, p: replace(s, orientation=p.orientation, place=p.place),
    ),
    "Turn": Skill("Turn", TurnParams, _turn_violations, _turn_effect),
}
