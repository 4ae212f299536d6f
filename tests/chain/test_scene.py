"""Scene files: the schema and every rejected input, with a clear message."""

import copy

import numpy as np
import pytest
import yaml

from manipla.chain import load_scene, scene_from_dict
from manipla.robots import SceneError


@pytest.fixture(scope="module")
def box_data(scene_file):
    return yaml.safe_load(scene_file("beam_over_box").read_text())


def test_object_poses_are_solved_by_inverse_kinematics(scene_file):
    problem, options, data = load_scene(scene_file("beam"))
    m = problem.mechanism
    assert np.linalg.norm(m.closure(problem.q_start)) < 1e-9
    T = m.object_pose(problem.q_goal)
    assert np.allclose(T[:3, 3], data["goal"]["object"]["xyz_m"], atol=1e-9)
    assert np.degrees(np.arctan2(T[1, 0], T[0, 0])) == pytest.approx(-20, abs=1e-6)
    assert options.intervals == 25


def test_json_and_yaml_give_the_same_problem(tmp_path, box_data):
    import json

    path = tmp_path / "scene.json"
    path.write_text(json.dumps(box_data))
    problem, _, _ = load_scene(path)
    assert problem.mechanism.nq == 10 and problem.mechanism.n_spheres == 2 * 12 + 21


def _broken(data, edit):
    data = copy.deepcopy(data)
    edit(data)
    return data


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda d: d.pop("arms"), "'arms' is a required property"),
        (lambda d: d.update(arms=d["arms"][:1]), "arms: .* is too short"),
        (lambda d: d.update(colour="red"), "Additional properties"),
        (lambda d: d["arms"][0].update(robot="puma"), r"arms\[0\]\.robot: .*no shipped robot 'puma'"),
        (lambda d: d["arms"][0]["base"].update(xyz_m=[0, 0]), r"arms\[0\]\.base\.xyz_m: .* is too short"),
        (lambda d: d["arms"][0]["grasp"].update(R=[[1, 0, 0], [0, 1, 0], [0, 0, 2]]), "not a rotation"),
        (
            lambda d: d["arms"][0]["grasp"].update(rpy_deg=[0, 0, 0]),
            r"arms\[0\]\.grasp: give the rotation as R or rpy_deg, not both",
        ),
        (
            lambda d: d["arms"][0]["spheres"][0].update(body="elbow_link"),
            r"arms\[0\]\.spheres\[0\]\.body: 'elbow_link' is not a body",
        ),
        (
            lambda d: d["arms"][0]["spheres"][0].update(radius_m=-1),
            r"arms\[0\]\.spheres\[0\]\.radius_m: -1 is less than or equal",
        ),
        (lambda d: d["start"].update(q_rad=[0.0] * 9), r"start\.q_rad: expected 10 joint values, got 9"),
        (lambda d: d.update(goal={}), "goal: give q_rad, q_deg or an object pose"),
        (lambda d: d["obstacles"].append({"cylinder": {}}), r"obstacles\[2\]: "),
        (lambda d: d["planner"].update(intervals=1), r"planner\.intervals: 1 is less than the minimum"),
        (lambda d: d.update(weights=[1, 1, 1]), "weights: .* is too short"),
        (
            lambda d: d["arms"][0]["spheres"][0].update(radius_m=float("nan")),
            r"arms\[0\]\.spheres\[0\]\.radius_m: nan is not a finite",
        ),
        (
            lambda d: d["obstacles"][0]["box"].update(half_extents_m=[float("nan"), 0.1, 0.1]),
            r"obstacles\[0\]\.box\.half_extents_m\[0\]: nan",
        ),
        (lambda d: d.update(weights=[float("nan"), 1, 1, 1, 1, 1]), r"weights\[0\]: nan"),
        (lambda d: d["arms"][1]["base"].update(xyz_m=[float("inf"), 0, 0]), r"arms\[1\]\.base\.xyz_m\[0\]: inf"),
        (lambda d: d["start"].update(q_rad=[float("nan")] * 10), r"start\.q_rad\[0\]: nan"),
    ],
)
def test_bad_scenes_are_rejected_with_the_reason(box_data, edit, message):
    with pytest.raises(SceneError, match=message):
        scene_from_dict(_broken(box_data, edit))


def test_unreachable_goal_pose_is_a_scene_error(box_data):
    data = _broken(box_data, lambda d: d.update(goal={"object": {"xyz_m": [1.0, 0.0, 3.0]}}))
    with pytest.raises(SceneError, match=r"goal\.object: the object pose cannot be reached"):
        scene_from_dict(data)


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(SceneError, match="not found"):
        load_scene(tmp_path / "absent.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("arms: [unclosed")
    with pytest.raises(SceneError, match="not valid YAML"):
        load_scene(bad)
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    with pytest.raises(SceneError, match=r"\(top level\): None is not of type 'object'"):
        load_scene(empty)


def test_a_scene_that_is_not_text_is_named(tmp_path):
    from manipla.chain.scene import load_scene

    bad = tmp_path / "scene.yaml"
    bad.write_bytes(b"name: x\xff\xfe\n")
    with pytest.raises(SceneError, match="scene.yaml: not a text file"):
        load_scene(bad)
