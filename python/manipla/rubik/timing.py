"""The timing rules of a Rubik plan, judged from its own numbers (each step's start, duration and joint
path) and the arms' robot files (their velocity and acceleration limits, read by MuJoCo).

- A motion takes at least the time its joint path needs at the full limits: a piecewise-linear path is
  followed exactly only if the arm stops at each corner, so each straight leg (consecutive collinear
  segments merged) is a rest-to-rest move, its least time the slowest joint's trapezoid (or triangle)
  profile; the step's duration is at least their sum.
- A Turn takes at least what its wrist-roll angle needs under the roll's limits.
- Both hands are present through every Turn: each arm's grasp is closed (from the end of its Grasp to
  the start of its next Release) over the whole of the turn's time interval, and the partner arm runs
  a position–force step (the compliant Hold) over all of it.
- No arm moves while it holds the cube during a turn's interval, unless that motion is the turn itself.
- The steps of one arm never overlap in time.
"""

from __future__ import annotations

import numpy as np

# Tolerances, each with its source:
TIME_TOL = 1e-6  # s: the plan file rounds each start and duration to 1 µs (SkillStep.to_dict), so an
# end (start + duration) may lie 1 µs from the time it stands for; times are compared
# in whole microseconds, where the float sums of decimal seconds cannot blur that bound
COLLINEAR_TOL = 1e-9  # unit-direction change below which two legs are one: the file rounds joints to 1e-12 rad,
# which turns the direction of a leg of ≥ 1 mrad by less than this


def trapezoid_time(distance: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Least rest-to-rest time of each joint over `distance` under |q̇| ≤ v, |q̈| ≤ a (either may be inf)."""
    out = np.zeros(len(distance))
    for j, (d, vj, aj) in enumerate(zip(np.abs(distance), v, a)):
        if d == 0 or (np.isinf(vj) and np.isinf(aj)):
            continue
        if np.isinf(aj):
            out[j] = d / vj
        elif np.isinf(vj) or d < vj * vj / aj:
            out[j] = 2 * np.sqrt(d / aj)  # accelerate half way, brake the rest
        else:
            out[j] = d / vj + vj / aj  # accelerate, cruise at vj, brake
    return out


def straight_legs(path: np.ndarray) -> list[np.ndarray]:
    """The path's joint displacements, one per straight leg (collinear segments merged, empty ones dropped)."""
    legs: list[np.ndarray] = []
    for dq in np.diff(path, axis=0):
        length = np.linalg.norm(dq)
        if length == 0:
            continue
        if legs and np.linalg.norm(dq / length - legs[-1] / np.linalg.norm(legs[-1])) <= COLLINEAR_TOL:
            legs[-1] = legs[-1] + dq
        else:
            legs.append(dq.copy())
    return legs


def least_motion_time(path: np.ndarray, v: np.ndarray, a: np.ndarray) -> float:
    return float(sum(trapezoid_time(leg, v, a).max() for leg in straight_legs(path)))


def check_timing(steps: list[dict], arms) -> tuple[list[tuple[int | None, str]], list[str]]:
    """(step, reason) of every timing violation; notes on what could not be judged.
    `arms`: per arm, an object with `velocity` and `acceleration` (arrays, or None where unknown)."""
    findings: list[tuple[int | None, str]] = []
    notes: list[str] = []
    for k, arm in enumerate(arms):
        if arm.velocity is None and arm.acceleration is None:
            notes.append(
                f"arm {k}'s robot file gives no velocity or acceleration limits: its motions' "
                f"least durations are not judged"
            )
    for i, s in enumerate(steps):
        if s["arm"] is None or s.get("path") is None:
            continue
        arm = arms[s["arm"]]
        v = arm.velocity if arm.velocity is not None else np.full(arm.nq, np.inf)
        a = arm.acceleration if arm.acceleration is not None else np.full(arm.nq, np.inf)
        path = np.asarray(s["path"], float)
        if s["skill"] == "Turn":
            roll = float(np.abs(np.diff(path[:, -1])).sum())
            need = float(trapezoid_time(np.array([roll]), v[-1:], a[-1:])[0])
            if s["duration"] < need - TIME_TOL:
                findings.append(
                    (
                        i,
                        f"the wrist rolls {np.degrees(roll):.1f}°, which needs at least {need:.3f} s "
                        f"under the roll's limits ({v[-1]:g} rad/s, {a[-1]:g} rad/s²); "
                        f"the step has {s['duration']:.3f} s",
                    )
                )
                continue
        need = least_motion_time(path, v, a)
        if s["duration"] < need - TIME_TOL:
            findings.append(
                (
                    i,
                    f"the joint path needs at least {need:.3f} s at the arm's velocity and "
                    f"acceleration limits (a rest-to-rest trapezoid per straight leg); "
                    f"the step has {s['duration']:.3f} s",
                )
            )
    findings += _overlaps(steps)
    findings += _turns(steps)
    return sorted(findings, key=lambda f: -1 if f[0] is None else f[0]), notes


_US = round(TIME_TOL * 1e6)


def _start(s: dict) -> int:
    """A step's start in whole µs."""
    return round(s["start"] * 1e6)


def _end(s: dict) -> int:
    """A step's end in whole µs."""
    return round(s["start"] * 1e6) + round(s["duration"] * 1e6)


def _s(t: float) -> str:
    return f"{t / 1e6:.6f} s"


def _overlaps(steps) -> list[tuple[int, str]]:
    out = []
    for arm in (0, 1):
        mine = sorted((i for i, s in enumerate(steps) if s["arm"] == arm), key=lambda i: (_start(steps[i]), i))
        latest = None  # the step of this arm that ends last so far
        for i in mine:
            if latest is not None and _end(steps[latest]) - _start(steps[i]) > _US:
                out.append(
                    (
                        i,
                        f"arm {arm} starts it at {_s(_start(steps[i]))}, while its step {latest} "
                        f"({steps[latest]['skill']}) runs until {_s(_end(steps[latest]))}",
                    )
                )
            if latest is None or _end(steps[i]) > _end(steps[latest]):
                latest = i
    return out


def grasp_intervals(steps, arm: int) -> list[tuple[int, float]]:
    """When the arm's gripper is closed (µs): from the end of each Grasp to the start of the next Release."""
    events = sorted(
        ((_start(s), i) for i, s in enumerate(steps) if s["arm"] == arm and s["skill"] in ("Grasp", "Release"))
    )
    out: list[tuple[int, float]] = []
    closed_at = None
    for _, i in events:
        s = steps[i]
        if s["skill"] == "Grasp" and closed_at is None:
            closed_at = _end(s)
        elif s["skill"] == "Release" and closed_at is not None:
            out.append((closed_at, _start(s)))
            closed_at = None
    if closed_at is not None:
        out.append((closed_at, np.inf))
    return out


def _covered(intervals, start: float, end: float) -> bool:
    """Whether the union of `intervals` (µs) covers [start, end] (to TIME_TOL)."""
    t = start
    for a, b in sorted(intervals):
        if a <= t + _US:
            t = max(t, b)
    return t >= end - _US


def _turns(steps) -> list[tuple[int, str]]:
    out = []
    grasps = {arm: grasp_intervals(steps, arm) for arm in (0, 1)}
    for i, turn in enumerate(steps):
        if turn["skill"] != "Turn" or turn["arm"] is None:
            continue
        s, e = _start(turn), _end(turn)
        span = f"[{s / 1e6:.6f}, {e / 1e6:.6f}] s"
        for arm in (turn["arm"], 1 - turn["arm"]):
            if not _covered(grasps[arm], s, e):
                out.append(
                    (i, f"arm {arm}'s grasp is not closed over the whole turn {span} (closed: {_show(grasps[arm])})")
                )
        partner = 1 - turn["arm"]
        compliant = [
            (_start(t), _end(t)) for t in steps if t["arm"] == partner and t["control"].get("kind") == "position-force"
        ]
        if not _covered(compliant, s, e):
            out.append(
                (
                    i,
                    f"the partner arm {partner} runs no compliant hold (a position–force step) over the "
                    f"whole turn {span}",
                )
            )
        for j, m in enumerate(steps):
            if j == i or m["arm"] is None or m.get("path") is None:
                continue
            lo, hi = max(s, _start(m)), min(e, _end(m))
            if hi - lo > _US and any(min(b, hi) - max(a, lo) > _US for a, b in grasps[m["arm"]]):
                out.append(
                    (
                        j,
                        f"arm {m['arm']} moves from {_s(lo)} to {_s(hi)} while it holds the cube "
                        f"during the turn of step {i} {span}",
                    )
                )
    return out


def _show(intervals) -> str:
    return ", ".join(f"{a / 1e6:.3f}–{b / 1e6:.3f} s" for a, b in intervals) or "never"
