"""Detours: the desired object path bent by a smooth bump over its blocked stretch.

A detour is a direction and an amplitude: every desired pose on the blocked
stretch is moved by amplitude × direction, with smooth ramps before and
after it. The directions are the six world axes and a circle of CIRCLE
directions perpendicular to the straight path (so a bend 30° off the
vertical, past a shelf, is among them). Per direction, only the
AMPLITUDES_PER_DIRECTION smallest amplitudes at which the object alone
clears every obstacle are candidates; the arms are checked later, on the
configurations that reach the bent poses (`initial.py`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mechanism import Mechanism

AXES = np.vstack([np.eye(3), -np.eye(3)])
CIRCLE = 12  # directions perpendicular to the straight path, 30° apart
DETOUR_AMPLITUDES = np.arange(0.05, 1.01, 0.05)  # m
AMPLITUDES_PER_DIRECTION = 4  # from the smallest at which the object alone clears


@dataclass(frozen=True)
class Detour:
    """Bend the blocked stretch by amplitude (m) along direction (a unit 3-vector)."""

    index: int  # of the direction in detour_directions(): the detours of one direction share seeds
    direction: np.ndarray
    amplitude: float

    def poses(self, targets: list[np.ndarray], shape: np.ndarray) -> list[np.ndarray]:
        """The desired 4×4 poses moved by shape(s) · amplitude · direction."""
        return [shifted(T, self.amplitude * k * self.direction) for T, k in zip(targets, shape)]


def bump(s: np.ndarray, blocked: np.ndarray) -> np.ndarray:
    """1 over the blocked stretch, smooth ramps to 0 before and after it."""
    a, b = s[blocked].min(), s[blocked].max()
    width = max(1e-3, min(0.2, a, 1 - b))
    rise = np.clip((s - (a - width)) / width, 0, 1)
    fall = np.clip(((b + width) - s) / width, 0, 1)
    ramp = np.minimum(rise, fall)
    return ramp * ramp * (3 - 2 * ramp)


def shifted(T: np.ndarray, offset: np.ndarray) -> np.ndarray:
    T = T.copy()
    T[:3, 3] += offset
    return T


def detour_directions(chord: np.ndarray) -> np.ndarray:
    """Unit directions to bend along: the world axes and a circle perpendicular to chord."""
    directions = list(AXES)
    n = np.linalg.norm(chord)
    if n > 1e-9:
        t = chord / n
        u = np.cross(t, [0.0, 0.0, 1.0])
        if np.linalg.norm(u) < 1e-6:  # a vertical path: any horizontal u
            u = np.cross(t, [1.0, 0.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(t, u)
        for angle in 2 * np.pi * np.arange(CIRCLE) / CIRCLE:
            d = np.cos(angle) * u + np.sin(angle) * v
            if all(d @ e < 0.999 for e in directions):  # not a repeat of an axis
                directions.append(d)
    return np.array(directions)


def detour_candidates(mech: Mechanism, targets: list[np.ndarray], shape: np.ndarray) -> list[Detour]:
    """The detours whose object alone clears, smallest amplitude first.

    Per direction, the AMPLITUDES_PER_DIRECTION smallest amplitudes from the
    first at which the object alone clears every obstacle; all sorted by
    amplitude, then by the object's clearance at that first amplitude (more
    free space first).
    """
    found = []
    moved = [(T, k) for T, k in zip(targets, shape) if k > 0]
    check = mech.object_clearance_fn.map(len(moved))
    R = np.hstack([T[:3, :3] for T, _ in moved])
    p = np.stack([T[:3, 3] for T, _ in moved], axis=1)
    k = np.array([k for _, k in moved])
    chord = targets[-1][:3, 3] - targets[0][:3, 3]
    for index, direction in enumerate(detour_directions(chord)):
        for amplitude in DETOUR_AMPLITUDES:
            clear = np.asarray(check(R, p + amplitude * direction[:, None] * k[None, :])).min()
            if clear >= 0:
                found += [(-clear, Detour(index, direction, float(a))) for a in DETOUR_AMPLITUDES if a >= amplitude][
                    :AMPLITUDES_PER_DIRECTION
                ]
                break
    found.sort(key=lambda c: (round(c[1].amplitude, 9), c[0], c[1].index))
    return [detour for _, detour in found]
