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

from .mechanism import Box, Floor, Mechanism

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
    k = np.array([k for _, k in moved])
    chord = targets[-1][:3, 3] - targets[0][:3, 3]
    clear_of = _object_clearance(mech, [T for T, _ in moved], k)
    for index, direction in enumerate(detour_directions(chord)):
        first, clear = _first_clearing(clear_of, direction, k.max(initial=0.0))
        if first is not None:
            found += [(-clear, Detour(index, direction, float(a))) for a in DETOUR_AMPLITUDES[first:]][
                :AMPLITUDES_PER_DIRECTION
            ]
    found.sort(key=lambda c: (round(c[1].amplitude, 9), c[0], c[1].index))
    return [detour for _, detour in found]


def _first_clearing(clear_at, direction: np.ndarray, k_max: float) -> tuple[int | None, float]:
    """(index of the smallest amplitude at which the object clears, its clearance), or (None, nan).

    Amplitudes are tried in order, skipping those that cannot clear: the
    clearance is 1-Lipschitz in every centre's position and a centre moves by
    k ≤ k_max per metre of amplitude, so at clearance c < 0 every amplitude
    less than −c / k_max further on still collides.
    """
    i = 0
    while i < DETOUR_AMPLITUDES.size:
        clear = clear_at(direction, DETOUR_AMPLITUDES[i])
        if clear >= 0:
            return i, clear
        reach = DETOUR_AMPLITUDES[i] - clear / k_max - 1e-9 if k_max > 0 else np.inf
        i = max(i + 1, int(np.searchsorted(DETOUR_AMPLITUDES, reach)))
    return None, float("nan")


def _object_clearance(mech: Mechanism, poses: list[np.ndarray], k: np.ndarray):
    """(direction, amplitude) ↦ the object's smallest clearance, the poses moved by
    amplitude · k · direction (every pose, sphere and obstacle at once, in NumPy; the formulas of
    `Mechanism._clearances`, each box's frame applied to the unmoved centres once)."""
    if not (mech.object_spheres and mech.obstacles and poses):
        return lambda direction, amplitude: np.inf
    local = np.array([c for c, _ in mech.object_spheres])
    radii = np.array([r for _, r in mech.object_spheres])
    R = np.stack([T[:3, :3] for T in poses])
    p = np.stack([T[:3, 3] for T in poses])
    centres = p[:, None, :] + local @ R.transpose(0, 2, 1)  # poses × spheres × 3
    floors = [centres[:, :, 2] - o.height - radii for o in mech.obstacles if isinstance(o, Floor)]
    boxes = [
        ((centres - np.asarray(o.centre)) @ np.asarray(o.rotation), np.asarray(o.rotation), np.asarray(o.half_extents))
        for o in mech.obstacles
        if isinstance(o, Box)
    ]

    def clearance(direction: np.ndarray, amplitude: float) -> float:
        shift = (amplitude * k)[:, None]  # poses × 1
        best = min((float((clear + shift * direction[2]).min()) for clear in floors), default=np.inf)
        for box_local, rotation, half in boxes:
            u = np.abs(box_local + shift[:, :, None] * (direction @ rotation)) - half
            outside = np.sqrt(np.sum(np.maximum(u, 0.0) ** 2, axis=-1) + 1e-18)
            best = min(best, float((outside + np.minimum(u.max(axis=-1), 0.0) - radii).min()))
        return best

    return clearance
