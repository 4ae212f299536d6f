"""Planning the shipped scenarios, and the documented failure statuses."""

import time
from dataclasses import replace

import casadi
import numpy as np
import pytest

from manipla.chain import ClosedChainProblem, load_scene, plan_closed_chain
from manipla.chain import compiled
from manipla.chain.checker import PathChecker
from manipla.chain.nlp import RitzNLP, Transcription
from manipla.chain.timing import time_scale

SCENARIOS = ["beam", "beam_over_box", "beam_6dof"]


@pytest.fixture(scope="module", params=SCENARIOS)
def planned(request, scene_file):
    problem, options, _ = load_scene(scene_file(request.param))
    return problem, plan_closed_chain(problem, options)


def test_scenarios_plan_and_pass_the_independent_check(planned):
    problem, result = planned
    assert result.status == "success", result.reason
    Q = result.path(np.linspace(0.0, 1.0, 1000))
    report = PathChecker(problem.mechanism).check(Q, problem.q_start, problem.q_goal)
    assert report.max_closure_residual <= 1e-9  # everywhere, not only at the knots
    assert report.min_clearance >= 0.0
    assert report.max_limit_violation == 0.0
    assert report.start_error < 1e-9 and report.goal_error < 1e-9
    assert result.stats.dense_residual <= 1e-12
    assert result.stats.knot_residual <= 1e-8


def test_spline_itself_is_not_closed_between_knots_but_the_executed_path_is(planned):
    _, result = planned
    assert result.stats.spline_residual > 1e-7  # why the projection exists
    assert result.stats.max_correction < 1e-2  # and it stays a small correction


def test_time_scaled_trajectory_respects_the_joint_limits(planned):
    problem, result = planned
    m = problem.mechanism
    trajectory = time_scale(result.path)
    t = np.linspace(0.0, trajectory.duration, 2001)
    Q, V, A = trajectory.sample(t)
    assert trajectory.duration > 0
    assert np.all(np.abs(V) <= m.velocity_limit * (1 + 1e-9))
    assert np.all(np.abs(A) <= m.acceleration_limit * (1 + 1e-9))
    assert np.abs(V[[0, -1]]).max() < 1e-9  # starts and ends at rest
    assert np.abs(Q[0] - problem.q_start).max() < 1e-9
    assert np.abs(Q[-1] - problem.q_goal).max() < 1e-9
    assert np.linalg.norm(np.asarray(m.closure_fn.map(t.size)(Q.T)), axis=0).max() < 1e-9


def test_the_detour_goes_over_the_box(box_scene):
    problem, options, _ = box_scene
    result = plan_closed_chain(problem, options)
    heights = [problem.mechanism.object_pose(q)[2, 3] for q in result.Q]
    assert max(heights) > 0.5 + 0.04  # box top plus the beam's sphere radius


def test_start_that_does_not_close_the_chain(box_scene):
    problem, options, _ = box_scene
    broken = replace(problem, q_start=problem.q_start + 1e-2)
    result = plan_closed_chain(broken, options)
    assert result.status == "invalid_start" and "does not close" in result.reason
    assert result.path is None
    import json

    data = json.loads(json.dumps(result.to_dict(), allow_nan=False))  # valid JSON: no NaN
    assert data["stats"]["objective"] is None and data["stats"]["min_clearance"] is None


def test_goal_outside_the_joint_limits_or_malformed(box_scene):
    problem, options, _ = box_scene
    result = plan_closed_chain(replace(problem, q_goal=problem.q_goal[:4]), options)
    assert result.status == "invalid_goal" and "10 finite" in result.reason
    result = plan_closed_chain(replace(problem, q_goal=np.full(10, np.nan)), options)
    assert result.status == "invalid_goal"


def test_goal_in_collision(scene_file):
    problem, options, _ = load_scene(scene_file("beam_over_box"))
    # Drop the beam at the goal into a new box standing where the goal is.
    from manipla.chain import Box, Mechanism

    m = problem.mechanism
    goal_xyz = m.object_pose(problem.q_goal)[:3, 3]
    blocked = Mechanism(m.arms, m.object_spheres, m.obstacles + [Box(goal_xyz, np.array([0.1, 0.1, 0.1]))])
    result = plan_closed_chain(ClosedChainProblem(blocked, problem.q_start, problem.q_goal), options)
    assert result.status == "invalid_goal" and "collision" in result.reason


def test_wall_blocking_every_path_gives_the_best_partial_path(scene_file):
    problem, options, _ = load_scene(scene_file("beam_over_box"))
    from manipla.chain import Box, Mechanism

    m = problem.mechanism
    wall = Box(np.array([1.0, 0.0, 1.5]), np.array([0.7, 0.05, 1.5]))  # between the arms, to 3 m
    walled = Mechanism(m.arms, m.object_spheres, [wall, *m.obstacles])
    result = plan_closed_chain(
        ClosedChainProblem(walled, problem.q_start, problem.q_goal), replace(options, sampling_time=0.5)
    )
    assert result.status == "no_initial_path"
    assert result.reason.startswith("no admissible initial path found: the clearance check failed: ")
    assert result.stats.initial_status == "clearance"
    # The reason names the checks that failed, with figures: clearance, and the sampling planner's end.
    assert "the straight path has clearance -0." in result.reason
    assert "no detour of up to 1 m lets the object alone clear" in result.reason
    assert "the sampling-based planner (OMPL BKPIECE1, 0.5 s) found none" in result.reason
    assert result.path is not None and result.Q.shape[0] > 0
    assert any(v.kind == "collision" for v in result.violations)
    assert not result.success


def test_solver_stopped_early_is_reported_not_hidden(box_scene):
    problem, options, _ = box_scene
    result = plan_closed_chain(problem, replace(options, max_iter=2, sampling_time=30.0))  # OMPL stops when found
    assert result.status == "solver_failed"
    assert result.reason.startswith("IPOPT stopped: Maximum_Iterations_Exceeded")
    assert "refined from OMPL's path instead: solver_failed" in result.reason  # the retry stopped too
    assert result.path is not None  # the best path found is returned
    assert result.stats.iterations == 2  # the first try's figures


def test_a_failed_refinement_is_retried_from_the_sampling_planners_path(scene_file, monkeypatch):
    """IPOPT made to fail once (from the straight path): the plan is refined again from OMPL's path."""
    from manipla.chain.nlp import NLPSolution, RitzNLP

    problem, options, _ = load_scene(scene_file("beam"))
    solve, calls = RitzNLP.solve, []

    def fails_first(self, C0, *args):
        calls.append(1)
        if len(calls) == 1:
            return NLPSolution(np.asarray(C0), float("nan"), 0, "Injected_Failure", False, 0.0)
        return solve(self, C0, *args)

    monkeypatch.setattr(RitzNLP, "solve", fails_first)
    result = plan_closed_chain(problem, replace(options, sampling_time=30.0))  # OMPL stops when found
    assert result.status == "success", result.reason
    assert result.stats.initial_path == "sampled" and result.stats.iterations > 0
    assert result.stats.dense_residual <= 1e-9 and result.stats.min_clearance >= 0


def test_result_serialises(box_scene):
    problem, options, _ = box_scene
    data = plan_closed_chain(problem, options).to_dict()
    assert data["status"] == "success"
    assert len(data["control_points"]) == options.intervals + 3
    assert data["stats"]["iterations"] > 0


def test_compiled_solver_gives_the_interpreted_plan(scene_file, monkeypatch):
    """In the suite's cache (the user cache, or $MANIPLA_CACHE, as the cube tables): the library of
    this shape is compiled here once per fresh cache, and found by its key after that, in this test
    and in later runs (seconds instead of about 30)."""
    generated, built = [], []  # C generated; solvers built (the interpreted one is named "ritz")
    generate_c, nlpsol = compiled.generate_c, casadi.nlpsol
    monkeypatch.setattr(compiled, "generate_c", lambda *a, **k: generated.append(1) or generate_c(*a, **k))
    monkeypatch.setattr(casadi, "nlpsol", lambda name, *a: built.append(name) or nlpsol(name, *a))
    problem, options, _ = load_scene(scene_file("beam"))
    interpreted = plan_closed_chain(problem, replace(options, intervals=4))
    built.clear()
    first = plan_closed_chain(problem, replace(options, intervals=4, compiled=True))
    how, name = first.stats.solver.split()
    if how == "compiled":  # a fresh cache: the C generated and compiled, once
        assert generated == [1] and built == ["ritz", "ritz_compiled"], first.stats.solver
        # the compiler's CPU is counted, in the set-up and so in the total
        assert 1.0 < first.stats.setup_time <= first.stats.cpu_time, first.stats
    else:  # compiled by an earlier run: loaded by the key alone
        assert how == "cached" and generated == [] and built == ["ritz_compiled"], first.stats.solver
    assert name.startswith("ritz-") and (compiled.cache_folder() / "chain" / name).is_file()
    assert first.status == interpreted.status == "success"
    C1, C2 = first.path.spline.control_points, interpreted.path.spline.control_points
    assert np.abs(C1 - C2).max() < 1e-8
    # the batched helpers now run from the same library, and give the interpreter's values
    m = problem.mechanism
    assert sorted(m._compiled) == sorted(fn.name() for fn in m.helper_functions())
    Q = first.Q[::50]
    H, J = m.batched(m.closure_jac_fn, Q.shape[0])(Q.T)
    H0, J0 = m.closure_jac_fn.map(Q.shape[0])(Q.T)
    assert np.abs(H - np.asarray(H0)).max() < 1e-15 and np.abs(J - np.asarray(J0)).max() < 1e-13
    problem.mechanism.solver_cache.clear()  # as a new process would start
    generated.clear(), built.clear()
    again = plan_closed_chain(problem, replace(options, intervals=4, compiled=True))
    assert again.stats.solver == f"cached {name}"
    # found by the shape's key: no C generated, no interpreted solver built
    assert generated == [] and built == ["ritz_compiled"]
    assert np.abs(again.path.spline.control_points - C1).max() < 1e-12


def test_a_failed_compile_leaves_no_file_and_falls_back(scene_file, tmp_path, monkeypatch):
    monkeypatch.setenv("MANIPLA_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", "false")  # a compiler that fails at once
    problem, options, _ = load_scene(scene_file("beam"))
    result = plan_closed_chain(problem, replace(options, intervals=3, compiled=True))
    assert result.success and result.stats.solver.startswith("interpreted: "), result.stats.solver
    assert "failed" in result.stats.solver
    assert list((tmp_path / "chain").iterdir()) == []  # neither a library nor its temporary folder


def test_the_cache_folder(monkeypatch, tmp_path):
    monkeypatch.setenv("MANIPLA_CACHE", str(tmp_path / "a"))
    assert compiled.cache_folder() == tmp_path / "a" and compiled.cache_folder(tmp_path) == tmp_path
    monkeypatch.setenv("MANIPLA_CACHE", "")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert compiled.cache_folder() == tmp_path / "xdg" / "manipla"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert compiled.cache_folder() == tmp_path / "home" / ".cache" / "manipla"


def test_set_up_is_timed_on_the_cpu_clock(scene_file, monkeypatch):
    """The set-up is a part of the CPU time, on the same clock: a wall clock that runs fast (a
    loaded machine) changes neither."""
    problem, options, _ = load_scene(scene_file("beam"))
    wall = iter(range(0, 10**9, 1000))
    monkeypatch.setattr(time, "perf_counter", lambda: float(next(wall)))
    monkeypatch.setattr(time, "monotonic", lambda: float(next(wall)))
    result = plan_closed_chain(problem, replace(options, intervals=5))
    assert result.success and 0 < result.stats.setup_time <= result.stats.cpu_time < 100, result.stats


def test_assembled_derivatives_equal_casadis_automatic_ones(box_scene):
    """The NLP's Jacobian and Hessian, assembled from per-point symbolic derivatives, are the exact
    derivatives that CasADi's AD gives of the whole problem (with extra clearance points too)."""
    problem, _, _ = box_scene
    nlp = RitzNLP(problem.mechanism, Transcription(6, 2, (0.31, 0.77), 6e-5))
    x, p, f, g = (nlp.problem[k] for k in ("x", "p", "f", "g"))
    lam_f, lam_g = casadi.MX.sym("lam_f"), casadi.MX.sym("lam_g", g.shape[0])
    auto_jac = casadi.Function("j", [x, p], [casadi.jacobian(g, x)])
    auto_hess = casadi.Function(
        "h", [x, p, lam_f, lam_g], [casadi.triu(casadi.hessian(lam_f * f + casadi.dot(lam_g, g), x)[0])]
    )
    jac_g, hess_lag = nlp.solver.get_function("nlp_jac_g"), nlp.solver.get_function("nlp_hess_l")
    rng = np.random.default_rng(3)
    m = problem.mechanism
    X = rng.uniform(np.tile(m.lower, x.shape[0] // m.nq), np.tile(m.upper, x.shape[0] // m.nq))
    G = nlp.quad_s.size
    R = np.hstack([problem.desired_pose(s)[:3, :3] for s in nlp.quad_s])
    P = np.concatenate([R.ravel(order="F"), rng.normal(size=3 * G), rng.uniform(0.2, 1.0, 6)])
    L = rng.normal(size=g.shape[0])
    J1, J2 = np.asarray(jac_g(X, P)[1]), np.asarray(auto_jac(X, P))
    H1, H2 = np.asarray(hess_lag(X, P, 0.7, L)), np.asarray(auto_hess(X, P, 0.7, L))
    assert np.abs(J1 - J2).max() <= 1e-12 * max(1.0, np.abs(J2).max())
    assert np.abs(H1 - H2).max() <= 1e-12 * max(1.0, np.abs(H2).max())
