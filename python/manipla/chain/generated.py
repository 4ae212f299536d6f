"""Seeded closed-chain scenes unlike the shipped ones, for tests and benchmarks.

Two IRp-6-like arms 2 m apart carry the 1 m beam from one side of an
obstacle to the other, as in `beam_over_box`, but the obstacle varies: a thin
wall (1–8 cm) under the beam's straight path, optionally a second box beside
it, different start and goal poses, and (6-DOF arms only, whose chain can
roll the beam) a goal tilted about the beam's own axis by up to 25°.

`generated_scene(seed)` returns a scene dict for `scene_from_dict`; the same
seed always gives the same scene. Draws whose start or goal cannot be
reached, or is not clear of the obstacles by the margin, are redrawn from
the same random stream, so every seed gives a valid scene.
"""

from __future__ import annotations

import numpy as np

from ..robots.errors import SceneError

DOWN_LEFT = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]
DOWN_RIGHT = [[-1, 0, 0], [0, 1, 0], [0, 0, -1]]
GUESS = {  # joint guesses (deg) for the IK of the start (beam at y < 0) and the goal (y > 0)
    5: ([-30, 100, -130, 30, 30, 30, 100, -130, 30, -30], [30, 100, -130, 30, -30, -30, 100, -130, 30, 30]),
    6: ([-30, 100, -130, 30, 0, 30, 30, 100, -130, 30, 0, -30], [30, 100, -130, 30, 0, -30, -30, 100, -130, 30, 0, 30]),
}


def tilted_6dof_scene(tilt_deg: float = 20.0) -> dict:
    """`beam_6dof` with the goal also rolled by tilt_deg about the beam's axis."""
    scene = _base(6, f"beam_6dof_tilt{tilt_deg:g}")
    scene["obstacles"] = [
        {"box": {"centre_m": [1.0, 0.0, 0.25], "half_extents_m": [0.2, 0.15, 0.25]}},
        {"floor": {"height_m": 0.0}},
    ]
    scene["start"]["object"] = {"xyz_m": [0.97, -0.40, 0.30], "rpy_deg": [0, 0, 10]}
    scene["goal"]["object"] = {"xyz_m": [1.03, 0.42, 0.40], "rpy_deg": [tilt_deg, 10, -12]}
    return scene


def _base(dof: int, name: str) -> dict:
    robot = "irp6_6dof" if dof == 6 else "irp6_5dof"
    start_guess, goal_guess = GUESS[dof]
    return {
        "name": name,
        "arms": [
            {
                "name": "left",
                "robot": robot,
                "base": {"xyz_m": [0.0, 0.0, 0.0]},
                "grasp": {"xyz_m": [-0.5, 0.0, 0.0], "R": DOWN_LEFT},
            },
            {
                "name": "right",
                "robot": robot,
                "base": {"xyz_m": [2.0, 0.0, 0.0], "rpy_deg": [0, 0, 180]},
                "grasp": {"xyz_m": [0.5, 0.0, 0.0], "R": DOWN_RIGHT},
            },
        ],
        "object": {
            "name": "beam",
            "spheres": [{"from_m": [-0.5, 0, 0], "to_m": [0.5, 0, 0], "count": 21, "radius_m": 0.04}],
        },
        "start": {"guess_deg": start_guess},
        "goal": {"guess_deg": goal_guess},
        "planner": {"intervals": 25, "margin_m": 0.005},
    }


def generated_scene(seed: int, dof: int | None = None) -> dict:
    """A seeded scene: wall 1–8 cm under the path, maybe a second box, maybe a tilted goal."""
    from .initial import min_clearance
    from .scene import scene_from_dict

    rng = np.random.default_rng(seed)
    for _ in range(100):
        scene = _draw(rng, seed, dof)
        try:
            problem, options, _ = scene_from_dict(scene)
        except SceneError:
            continue
        m = problem.mechanism
        ends = np.vstack([problem.q_start, problem.q_goal])
        inside = np.all((ends >= m.lower) & (ends <= m.upper))
        if inside and min_clearance(m, ends).min() > 2 * options.margin:
            return scene
    raise RuntimeError(f"seed {seed}: no valid scene in 100 draws")


def _r(value: float, digits: int = 4) -> float:
    return round(float(value), digits)


def _draw(rng: np.random.Generator, seed: int, dof: int | None) -> dict:
    dof = dof or int(rng.choice([5, 6]))
    scene = _base(dof, f"generated_{seed}_{dof}dof")
    thickness = rng.uniform(0.01, 0.08)
    height = rng.uniform(0.35, 0.6)
    wall: dict[str, object] = {
        "name": "wall",
        "centre_m": [_r(1.0 + rng.uniform(-0.05, 0.05)), _r(rng.uniform(-0.05, 0.05)), _r(height / 2)],
        "half_extents_m": [_r(rng.uniform(0.2, 0.35)), _r(thickness / 2), _r(height / 2)],
        "rpy_deg": [0, 0, _r(rng.uniform(-10, 10), 2)],
    }
    obstacles: list[dict[str, dict[str, object]]] = [{"box": wall}]
    if rng.random() < 0.5:  # a second, lower box beside the wall, on either side
        side = rng.choice([-1.0, 1.0])
        h2 = rng.uniform(0.08, 0.2)
        obstacles.append(
            {
                "box": {
                    "name": "box",
                    "centre_m": [_r(1.0 + rng.uniform(-0.3, 0.3)), _r(side * rng.uniform(0.12, 0.2)), _r(h2 / 2)],
                    "half_extents_m": [_r(rng.uniform(0.05, 0.12)), _r(rng.uniform(0.03, 0.06)), _r(h2 / 2)],
                }
            }
        )
    obstacles.append({"floor": {"height_m": 0.0}})
    scene["obstacles"] = obstacles
    tilt = rng.uniform(-25, 25) if dof == 6 else 0.0
    pitch = rng.uniform(-10, 10) if dof == 6 else 0.0
    scene["start"]["object"] = {
        "xyz_m": [
            _r(0.97 + rng.uniform(-0.04, 0.04)),
            _r(-0.40 + rng.uniform(-0.04, 0.04)),
            _r(rng.uniform(0.28, 0.40)),
        ],
        "rpy_deg": [0, 0, _r(10 + rng.uniform(-8, 8), 2)],
    }
    scene["goal"]["object"] = {
        "xyz_m": [
            _r(1.03 + rng.uniform(-0.04, 0.04)),
            _r(0.42 + rng.uniform(-0.04, 0.04)),
            _r(rng.uniform(0.30, 0.45)),
        ],
        "rpy_deg": [_r(tilt, 2), _r(pitch, 2), _r(-12 + rng.uniform(-8, 8), 2)],
    }
    return scene
