"""Joint references along planned paths: the Rubik planner's durations (or a little more), stops at every vertex, limits kept."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from manipla.rubik.costs import CostModel
from manipla.skills.trajectory import JointPath

VELOCITY = np.array([1.5, 1.2, 1.2, 2.0, 2.5, 3.0])
ACCELERATION = np.array([3.0, 2.5, 2.5, 4.0, 5.0, 6.0])
COSTS = CostModel()
V, A = VELOCITY * COSTS.speed, ACCELERATION * COSTS.acceleration  # what the planner times with

paths = st.lists(st.lists(st.floats(-3, 3), min_size=6, max_size=6), min_size=2, max_size=5).map(np.array)


@given(paths)
@settings(max_examples=60, deadline=None)
def test_a_path_keeps_the_limits_and_takes_at_least_the_planners_time(waypoints):
    path = JointPath.through(waypoints, V, A)
    planned = COSTS.path_time(waypoints, VELOCITY, ACCELERATION)
    assert planned - 1e-12 <= path.duration <= 1.1 * planned + 1e-12  # never faster than the limits allow
    times = np.linspace(0, path.duration, 400)
    samples = [path.at(t) for t in times]
    q = np.array([s[0] for s in samples])
    qd = np.array([s[1] for s in samples])
    qdd = np.array([s[2] for s in samples])
    assert np.allclose(q[0], waypoints[0]) and np.allclose(path.at(path.duration + 1)[0], waypoints[-1])
    assert (np.abs(qd) <= V * (1 + 1e-9)).all()
    assert (np.abs(qdd) <= A * (1 + 1e-9)).all()
    # integrating the velocity gives the positions: the three are one motion
    assert np.allclose(q[-1] - q[0], np.trapezoid(qd, times, axis=0), atol=2e-2 * max(1.0, np.abs(q[-1] - q[0]).max()))


def test_one_moving_joint_takes_exactly_the_planners_time():
    waypoints = np.array([[0.0] * 6, [0, 0, 0, 0, 0, 2.0], [0, 0, 0, 0, 0, 1.9]])
    path = JointPath.through(waypoints, V, A)
    assert path.duration == pytest.approx(COSTS.path_time(waypoints, VELOCITY, ACCELERATION), abs=1e-12)


def test_it_stops_at_every_vertex():
    waypoints = np.array([[0.0] * 6, [1.0, 0, 0, 0, 0, 0], [1.0, 1.0, 0, 0, 0, 0]])
    path = JointPath.through(waypoints, V, A)
    first = path.segments[0].duration
    q, qd, _ = path.at(first)
    assert np.allclose(q, waypoints[1]) and np.allclose(qd, 0.0, atol=1e-9)


def test_a_path_that_does_not_move_takes_no_time():
    path = JointPath.through(np.zeros((3, 6)), V, A)
    assert path.duration == 0.0 and np.allclose(path.at(0.5)[0], 0.0)


def test_non_finite_waypoints_are_refused():
    with pytest.raises(ValueError, match="path: waypoints must be finite"):
        JointPath.through(np.array([[0.0] * 6, [np.nan] * 6]), V, A)


def test_limits_that_do_not_fit_the_path_are_refused():
    with pytest.raises(ValueError, match="path: need a positive velocity and acceleration limit for each of 6 joints"):
        JointPath.through(np.zeros((2, 6)), V[:5], A[:5])


def test_a_move_too_small_for_floats_is_no_move():
    """A difference of a subnormal number (hypothesis found 2.2e-313 rad) made the trapezoid's acceleration
    overflow and the reference NaN."""
    waypoints = np.array([[0.0] * 6, [0, 0, 0, 0, 0, 2.2250738585e-313]])
    path = JointPath.through(waypoints, V, A)
    assert path.duration == 0.0 and np.isfinite(path.at(0.0)[0]).all()
