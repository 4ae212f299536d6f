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
    moved = [(T, k) for T, k in zip(targets, shape) if k > 0]
    k = np.array([k for _, k in moved])
    chord = targets[-1][:3, 3] - targets[0][:3, 3]
    directions = detour_directions(chord)
    first, clear = _first_clearing(_object_clearance(mech, [T for T, _ in moved], k), directions, k.max(initial=0.0))
    found = [
        (-clear[index], Detour(index, direction, float(a)))
        for index, direction in enumerate(directions)
        if first[index] >= 0
        for a in DETOUR_AMPLITUDES[first[index] :][:AMPLITUDES_PER_DIRECTION]
    ]
    found.sort(key=lambda c: (round(c[1].amplitude, 9), c[0], c[1].index))
    return [detour for _, detour in found]


def _first_clearing(clear_at, directions: np.ndarray, k_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Per direction, the index of the smallest amplitude at which the object clears (−1: none) and
    its clearance there.

    Amplitudes are tried in order, every direction still searching at once,
    skipping those that cannot clear: the clearance is 1-Lipschitz in every
    centre's position and a centre moves by k ≤ k_max per metre of
    amplitude, so at clearance c < 0 every amplitude less than −c / k_max
    further on still collides.
    """
    count = len(directions)
    at = np.zeros(count, dtype=int)
    first, clear_first = np.full(count, -1), np.full(count, np.nan)
    active = np.arange(count)
    while active.size:
        clear = clear_at(directions[active], DETOUR_AMPLITUDES[at[active]])
        done = clear >= 0
        first[active[done]], clear_first[active[done]] = at[active[done]], clear[done]
        rest, clear = active[~done], clear[~done]
        reach = DETOUR_AMPLITUDES[at[rest]] - clear / k_max - 1e-9 if k_max > 0 else np.full(rest.size, np.inf)
        at[rest] = np.maximum(at[rest] + 1, np.searchsorted(DETOUR_AMPLITUDES, reach))
        active = rest[at[rest] < DETOUR_AMPLITUDES.size]
    return first, clear_first


def _object_clearance(mech: Mechanism, poses: list[np.ndarray], k: np.ndarray):
    """(directions D × 3, amplitudes D) ↦ the object's smallest clearance with the poses moved by
    amplitude · k · direction, for each of the D (every pose, sphere and obstacle at once, in NumPy;
    the formulas of `Mechanism._clearances`, each box's frame applied to the unmoved centres once)."""
    if not (mech.object_spheres and mech.obstacles and poses):
        return lambda directions, amplitudes: np.full(len(amplitudes), np.inf)
    local = np.array([c for c, _ in mech.object_spheres])
    radii = np.array([r for _, r in mech.object_spheres])
    R = np.stack([T[:3, :3] for T in poses])
    p = np.stack([T[:3, 3] for T in poses])
    centres = p[:, None, :] + local @ R.transpose(0, 2, 1)  # poses × spheres × 3
    # a floor's clearance moves with the pose's height: its smallest per pose moves the same
    floors = [(centres[:, :, 2] - o.height - radii).min(axis=1) for o in mech.obstacles if isinstance(o, Floor)]
    boxes = [
        ((centres - np.asarray(o.centre)) @ np.asarray(o.rotation), np.asarray(o.rotation), np.asarray(o.half_extents))
        for o in mech.obstacles
        if isinstance(o, Box)
    ]

    def clearance(directions: np.ndarray, amplitudes: np.ndarray) -> np.ndarray:
        shift = amplitudes[:, None] * k[None, :]  # D × poses
        best = np.full(len(amplitudes), np.inf)
        for lowest in floors:
            best = np.minimum(best, (lowest[None, :] + shift * directions[:, 2, None]).min(axis=1))
        for box_local, rotation, half in boxes:
            offset = shift[:, :, None, None] * (directions @ rotation)[:, None, None, :]  # D × poses × 1 × 3
            u = np.abs(box_local[None] + offset) - half
            outside = np.sqrt(np.sum(np.maximum(u, 0.0) ** 2, axis=-1) + 1e-18)
            best = np.minimum(best, (outside + np.minimum(u.max(axis=-1), 0.0) - radii).min(axis=(1, 2)))
        return best

    return clearance
