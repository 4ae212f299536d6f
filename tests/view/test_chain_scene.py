"""A closed-chain trajectory's scene: the MuJoCo arms carry the planner's object along q(t)."""

import json

import numpy as np
import pytest
import viser

from manipla.robots.transforms import inverse

from .conftest import CHAIN_TRAJECTORY


@pytest.fixture(scope="module")
def scene():
    from manipla.view.chain import ChainScene

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield ChainScene(server, json.loads(CHAIN_TRAJECTORY.read_text()), CHAIN_TRAJECTORY)
    server.stop()


def test_both_grippers_hold_the_object_at_every_sample_of_the_trajectory(scene):
    data, mech = scene.sim.data, scene.mechanism
    for t in scene.t:
        q = scene.pose(t)
        T_object = mech.object_pose(q)
        for name, arm in zip(scene.names, mech.arms):
            site = scene.sim.arm(name).tool_site
            tool = np.eye(4)
            tool[:3, :3], tool[:3, 3] = data.site_xmat[site].reshape(3, 3), data.site_xpos[site]
            assert np.allclose(tool @ inverse(arm.grasp), T_object, atol=1e-6), (name, t)


def test_between_samples_the_joints_run_straight_and_the_ends_are_the_first_and_last(scene):
    assert np.allclose(scene.q_at(0.0), scene.q[0]) and np.allclose(scene.q_at(scene.duration), scene.q[-1])
    middle = (scene.t[3] + scene.t[4]) / 2
    assert np.allclose(scene.q_at(middle), (scene.q[3] + scene.q[4]) / 2)


def test_the_panel_gives_the_joints_the_object_pose_and_the_closure(scene):
    text = scene.show(scene.duration / 2)
    assert text.count(" °") == 2 and "object at (" in text
    residual = float(text.split("closure residual ")[1].split()[0])
    assert residual < 1e-3
