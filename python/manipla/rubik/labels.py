"""What each step of a plan file does, in words short enough for a timeline.

A step's parameters alone do not say it: a Turn names the face move it
makes, but the turning arm may grip the opposite face two layers deep
(turning those two layers is the same move against the rest), and a
Transfer to the hands is the pick-up the first time and an in-hand
reorientation afterwards. So the labels read the plan from its start: the
turning arm's grip is its last Grasp, and the cube is in the hands from a
Transfer to the hands until a Transfer to the stand.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .grasps import Grasp
from .orientation import ROTATIONS, quarter_rotation


_POWER = {-1: "", 1: "'", -2: "2", 2: "2"}  # a layer's quarters about its outward normal → the move's suffix


@dataclass(frozen=True)
class Label:
    """`full` for a table row, `short` where room is scarce (a timeline bar), `tiny` for the
    narrowest bars (empty: none)."""

    full: str
    short: str
    tiny: str = ""


def step_labels(steps: list[dict]) -> list[Label]:
    """One label per step of a plan file's ``steps``."""
    grips: dict[int, Grasp] = {}
    in_hands, orientation = False, None
    out = []
    for step in steps:
        skill, p = step["skill"], step["params"]
        if skill == "Grasp":
            grips[step["arm"]] = Grasp(**p["grasp"])
        if skill == "Turn":
            out.append(_turn(p, grips.get(step["arm"])))
        elif skill == "Transfer":
            out.append(_transfer(p, in_hands, orientation))
            in_hands, orientation = p["place"] == "hands", p["orientation"]
        elif skill in ("Reach", "Grasp") and p.get("grasp"):
            name = Grasp(**p["grasp"]).name
            out.append(Label(name, name))
        elif skill == "Reach":
            out.append(
                Label("out of the way", "away") if step.get("note") == "out of the way" else Label("home", "home")
            )
        elif skill == "Hold":
            out.append(_hold(grips.get(step["arm"])))
        elif skill == "Localize":
            out.append(Label("Localize", "Localize", "cam"))
        else:
            out.append(Label("", ""))
    return out


def gripped_move(move: str, grip: Grasp | None) -> str:
    """The move as the turning arm makes it: `move` itself when it grips that face one layer
    deep, else the wide move of the face it grips (its two layers: Uw' is D' against the rest)."""
    if grip is None or grip.face == move[0]:
        return move
    return f"{grip.face}w{move[1:]}"


def _turn(p: dict, grip: Grasp | None) -> Label:
    move = p.get("move") or p["face"] + _POWER[p["quarters"]]
    made = gripped_move(move, grip)
    angle = f"{p['quarters'] * 90:+d}°"
    if made == move:
        return Label(f"{move} {angle}", move)
    return Label(f"{made} {angle} ≡ {move}", f"{made}≡{move}")


def _hold(grip: Grasp | None) -> Label:
    """Face and layer count only: the roll of the last Grasp is stale once the arm has turned."""
    if grip is None:
        return Label("holds", "")
    return Label(f"{grip.face}, {'one layer' if grip.depth == 1 else 'two layers'}", f"{grip.face}/{grip.depth}")


def _transfer(p: dict, in_hands: bool, before: int | None) -> Label:
    if p["place"] == "stand":
        return Label("to the stand", "to stand")
    if not in_hands:
        return Label("to the hands", "to hands")
    turn = _rotation_name(ROTATIONS[p["orientation"]] @ ROTATIONS[before].T) if before is not None else ""
    return Label(f"reorient {turn}".rstrip(), "reorient", "↻")


def _rotation_name(R: np.ndarray) -> str:
    """A quarter or half turn about a world axis as 'x+90°', else the angle alone."""
    for name, axis in zip("xyz", np.eye(3)):
        for quarters in (1, -1, 2):
            if np.allclose(quarter_rotation(axis, quarters), R):
                return f"{name}{quarters * 90:+d}°"
    angle = np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))
    return f"{angle:.0f}°"
