"""An agents run log's scene: the arms where their EDPs said they were, and each agent's behaviour."""

import base64
import json

import numpy as np
import pytest
import viser
import yaml

from manipla.agents.messages import JointState, decode

from .conftest import EXAMPLES


@pytest.fixture(scope="module")
def log_file(tmp_path_factory):
    """A real run's log: the shipped dual-arm system for 0.3 s of its (in-process) clock."""
    from manipla.agents.launcher import build_system

    path = tmp_path_factory.mktemp("run") / "run.jsonl"
    system = build_system(yaml.safe_load((EXAMPLES / "agents" / "dual_arm_push.yaml").read_text()), log_path=path)
    system.start()
    system.run(0.3)
    system.stop()
    return path


@pytest.fixture(scope="module")
def scene(log_file):
    from manipla.view import load
    from manipla.view.runlog import RunLogScene

    kind, entries = load(log_file)
    assert kind == "runlog"
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield RunLogScene(server, entries)
    server.stop()


def states(log_file, arm):
    out = []
    for line in log_file.read_text().splitlines():
        e = json.loads(line)
        if e["kind"] == "message" and e["topic"] == f"{arm}/state" and "data" in e:
            _, body = decode(base64.b64decode(e["data"]))
            if isinstance(body, JointState):
                out.append((e["t"], np.array(body.q)))
    return out


def test_each_arm_stands_where_its_edp_last_said_it_was(scene, log_file):
    data = scene.world.scene.data
    for arm in ("edp1", "edp2"):
        reports = states(log_file, arm)
        assert len(reports) > 50
        tool = scene.world.scene.arm(arm).tool_site
        positions = []
        for t, q in reports[::25]:
            scene.pose(t + 1e-4)
            assert np.allclose(data.qpos[scene.world.scene.arm(arm).qpos], q)
            positions.append(data.site_xpos[tool].copy())
        assert np.linalg.norm(positions[-1] - positions[0]) > 0.01, "the arm reached: its tool moved"


def test_the_panel_says_what_every_agent_is_doing_then(scene, log_file):
    entries = [json.loads(line) for line in log_file.read_text().splitlines()]
    t = 0.2
    behaviour, state = {}, {}
    for e in entries:
        if e["kind"] in ("switch", "lifecycle") and e["t"] <= t:
            (behaviour if e["kind"] == "switch" else state)[e["agent"]] = e["after"]
    text = scene.show(t)
    assert len(behaviour) == 8
    for agent in behaviour:
        assert f"- {agent}: {state[agent]}, {behaviour[agent]}" in text
    assert "edp1 joints: " in text and "edp2 joints: " in text


def test_the_timeline_steps_are_the_mps_behaviour_switches(scene, log_file):
    switches = [json.loads(line) for line in log_file.read_text().splitlines() if '"switch"' in line]
    assert [s.name for s in scene.steps] == [f"mp: {e['after']}" for e in switches if e["agent"] == "mp"]


def test_a_log_without_a_world_still_shows_what_the_agents_did(tmp_path):
    from manipla.agents.runlog import RunLog
    from manipla.view import load
    from manipla.view.runlog import RunLogScene

    path = tmp_path / "bare.jsonl"
    log = RunLog(path)
    log.write("switch", 0.0, agent="ecp", before=None, after="reach")
    log.write("switch", 0.5, agent="ecp", before="reach", after="idle")
    log.close()
    kind, entries = load(path)
    assert kind == "runlog"
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        scene = RunLogScene(server, entries)
        assert scene.world is None and [s.name for s in scene.steps] == ["ecp: reach", "ecp: idle"]
        assert "- ecp: ?, reach" in scene.show(0.2) and "- ecp: ?, idle" in scene.show(0.6)
    finally:
        server.stop()
