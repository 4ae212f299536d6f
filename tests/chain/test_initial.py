"""The initial path: detours in any direction, several seeds, a sampling fallback, honest reasons."""

import copy
import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from manipla.chain import load_scene, plan_closed_chain, scene_from_dict
from manipla.chain.checker import PathChecker
from manipla.chain.generated import generated_scene, tilted_6dof_scene
from manipla.chain.detours import detour_directions
from manipla.chain.initial import (
    TRACKING_TOLERANCE,
    InitialStatus,
    Source,
    initial_path,
    min_clearance,
    reach_poses,
    sampled_initial_path,
)
from manipla.robots import SceneError
from manipla.robots.transforms import interpolate_pose, pose, rot_x

DATA = Path(__file__).parent / "data"


def _initial(problem, options, **kw):
    return initial_path(
        problem.mechanism, problem.desired_pose, problem.q_start, problem.q_goal, problem.weights, options.margin, **kw
    )


def _assert_admissible(problem, options, init):
    m = problem.mechanism
    assert init.admissible and init.status is InitialStatus.FOUND, init.reason
    assert np.abs(init.Q[0] - problem.q_start).max() == 0 and np.abs(init.Q[-1] - problem.q_goal).max() == 0
    assert np.linalg.norm(np.asarray(m.closure_fn.map(init.Q.shape[0])(init.Q.T)), axis=0).max() < 1e-9
    assert min_clearance(m, init.Q).min() >= (options.margin if init.source is not Source.SAMPLED else 0.0)
    assert np.all(init.Q >= m.lower - 1e-12) and np.all(init.Q <= m.upper + 1e-12)


def test_detour_directions_include_a_circle_perpendicular_to_the_path():
    chord = np.array([0.06, 0.82, 0.1])
    D = detour_directions(chord)
    assert np.allclose(np.linalg.norm(D, axis=1), 1.0)
    assert any(np.allclose(d, [0, 0, 1]) for d in D) and any(np.allclose(d, [0, -1, 0]) for d in D)
    perpendicular = D[np.abs(D @ chord) < 1e-9]
    assert len(perpendicular) >= 10  # not only the axes: a circle around the path
    angles = np.sort(np.arctan2(perpendicular @ np.cross(chord, [0, 0, 1]), perpendicular[:, 2]))
    assert np.diff(angles).max() <= np.radians(60) + 1e-9  # no wide gap in the circle


def test_unreachable_poses_give_an_infinite_or_large_error_not_an_exception(box_scene):
    problem, _, _ = box_scene
    m = problem.mechanism
    T = m.object_pose(problem.q_start)
    far = [pose(T[:3, 3] + [0, 0, 3.0], T[:3, :3] @ rot_x(np.pi - 1e-3)), pose(T[:3, 3], T[:3, :3] @ rot_x(np.pi))]
    Q, err = reach_poses(m, far, np.vstack([problem.q_start] * 2), np.ones(6), iterations=100)
    assert Q.shape == (2, m.nq) and np.all(np.isfinite(Q))
    assert np.all(err > TRACKING_TOLERANCE)


def test_a_guess_that_made_the_ik_raise_loads_or_is_a_scene_error():
    """This guess once ended in numpy's LinAlgError ("Singular matrix") inside the goal's IK."""
    scene = tilted_6dof_scene(20)
    scene["goal"]["guess_deg"] = [
        74.82,
        96.68,
        -80.49,
        61.91,
        49.84,
        -74.71,
        -81.17,
        48.44,
        -85.74,
        46.09,
        -0.41,
        -10.37,
    ]
    try:
        problem, _, _ = scene_from_dict(scene)
    except SceneError as exc:
        assert "cannot be reached" in str(exc)
    else:
        assert np.linalg.norm(problem.mechanism.closure(problem.q_goal)) < 1e-9


def test_goal_tilted_about_the_beam_axis_plans():
    """Issue 19's failing case: 6-DOF arms, the goal rolled 20° about the beam's own axis."""
    problem, options, _ = scene_from_dict(tilted_6dof_scene(20))
    goal = problem.mechanism.object_pose(problem.q_goal)
    start = problem.mechanism.object_pose(problem.q_start)
    roll = np.degrees(np.arctan2(goal[2, 1], goal[2, 2]))
    assert roll == pytest.approx(20, abs=1e-6) and abs(np.arctan2(start[2, 1], start[2, 2])) < 1e-9
    result = plan_closed_chain(problem, options)
    assert result.status == "success", result.reason
    report = PathChecker(problem.mechanism).check(result.path(np.linspace(0, 1, 400)), problem.q_start, problem.q_goal)
    assert report.ok(), report


def test_every_witnessed_generated_scene_plans_densely_admissible():
    """Walls of 1–8 cm, a second box, goals tilted up to 25°, 5- and 6-DOF arms (seeded).

    Each scene is feasible: OMPL's BKPIECE1 found a collision-free closed path
    for it (`benchmarks/closed_chain.py --suite generated --witness`, fixed in
    the data file with the scene's digest, so a changed generator shows here)."""
    witnessed = json.loads((DATA / "generated_witnessed.json").read_text())
    assert {w["dof"] for w in witnessed} == {5, 6} and max(abs(w["tilt_deg"]) for w in witnessed) > 20
    assert any(w["obstacles"] == 2 for w in witnessed)  # a wall and a second box (and the floor)
    for w in witnessed:
        assert all(o["success"] for o in w["ompl"].values())
        scene = generated_scene(w["seed"])
        assert hashlib.sha256(json.dumps(scene, sort_keys=True).encode()).hexdigest() == w["digest"]
        problem, options, _ = scene_from_dict(scene)
        result = plan_closed_chain(problem, options)
        assert result.status == "success", (w["seed"], result.reason)
        # Densely (the planner's check, 40 samples per interval), then independently (Pinocchio + coal,
        # fewer samples: its Python loop over spheres costs ≈ 0.1 s a sample here).
        assert result.s.size >= 1000 and result.stats.dense_residual <= 1e-9 and result.stats.min_clearance >= 0
        Q = result.path(np.linspace(0, 1, 41))
        report = PathChecker(problem.mechanism).check(Q, problem.q_start, problem.q_goal)
        assert report.ok(), (w["seed"], report)


def test_detours_that_miss_their_poses_fail_the_tracking_check_and_the_reason_says_so(box_scene, monkeypatch):
    """5-DOF arms cannot roll the beam: asked to, every detour clears but misses its poses.
    The reason then names tracking with its figure, not a clearance."""
    import manipla.chain.initial as initial

    problem, options, _ = box_scene
    m = problem.mechanism
    A, B = m.object_pose(problem.q_start), m.object_pose(problem.q_goal)

    def rolled(s):
        T = interpolate_pose(A, B, s)
        T[:3, :3] = T[:3, :3] @ rot_x(np.radians(30) * np.sin(np.pi * s))
        return T

    candidates = initial.detour_candidates
    monkeypatch.setattr(initial, "detour_candidates", lambda *a: candidates(*a)[:4])  # fast: the first four
    init = initial_path(
        m, rolled, problem.q_start, problem.q_goal, problem.weights, options.margin, points=21, sampling_time=0.0
    )
    assert init.status is InitialStatus.TRACKING and not init.admissible
    assert init.reason.startswith("the tracking check failed: the straight path has clearance -0.")
    assert "those that clear miss their poses (best tracking error" in init.reason
    assert "none reaches its poses" in init.reason and "best clearance" not in init.reason
    assert init.min_clearance >= options.margin > init.max_tracking_error * 0  # it clears; it does not track
    assert init.max_tracking_error >= TRACKING_TOLERANCE


def test_a_straight_path_outside_the_joint_limits_is_not_admissible(box_scene, monkeypatch):
    """A straight path that leaves the joint limits (and collides): the limits check is named first."""
    import manipla.chain.initial as initial

    problem, options, _ = box_scene
    m = problem.mechanism
    narrow = copy.copy(m)  # the same functions; narrower limits
    Q, _ = reach_poses(
        narrow, [problem.desired_pose(0.5)], ((problem.q_start + problem.q_goal) / 2)[None, :], problem.weights
    )
    beyond = Q[0] - np.maximum(problem.q_start, problem.q_goal)
    joint = int(np.argmax(beyond))  # the joint that overshoots both ends most on the way
    assert beyond[joint] > 0.01
    narrow.upper = narrow.upper.copy()
    narrow.upper[joint] = max(problem.q_start[joint], problem.q_goal[joint]) + 1e-6
    candidates = initial.detour_candidates
    monkeypatch.setattr(initial, "detour_candidates", lambda *a: candidates(*a)[:2])  # fast: the first two
    init = initial_path(
        narrow,
        problem.desired_pose,
        problem.q_start,
        problem.q_goal,
        problem.weights,
        options.margin,
        points=21,
        sampling_time=0.0,
    )
    assert not init.admissible
    assert "the straight path leaves the joint limits by" in init.reason


def test_a_shelf_above_the_start_side_needs_a_detour_off_the_axes():
    """Every axis-aligned bend of the desired path collides here (as found before the circle of
    directions existed); a bend 30° off the vertical clears."""
    problem, options, _ = load_scene(DATA / "shelf_over_wall.yaml")
    init = _initial(problem, options, sampling_time=0.0)
    _assert_admissible(problem, options, init)
    assert init.source is Source.DETOUR
    direction = init.detour.direction
    assert np.abs(direction).max() < 0.99  # not along a world axis


def test_the_sampling_planner_gives_an_admissible_initial_path():
    problem, options, _ = load_scene(DATA / "shelf_over_wall.yaml")
    init, why = sampled_initial_path(problem.mechanism, problem.q_start, problem.q_goal, options.margin, 10.0, 51)
    assert why == ""
    assert init.source is Source.SAMPLED
    _assert_admissible(problem, options, init)


def test_the_scene_generator_is_seeded_and_draws_only_valid_ends():
    scene = generated_scene(11)
    assert scene == generated_scene(11) != generated_scene(12)
    problem, options, _ = scene_from_dict(copy.deepcopy(scene))
    m = problem.mechanism
    ends = np.vstack([problem.q_start, problem.q_goal])
    assert min_clearance(m, ends).min() > 2 * options.margin
    assert max(np.linalg.norm(m.closure(q)) for q in ends) < 1e-9
