"""`manipla view --live`: a real system over Zenoh on loopback, watched by the viewer's subscriber side.

The supervised arm (the shortest shipped system: an MP, an ECP ramping the
joints, a MuJoCo EDP) runs in three processes for 3.5 s; the live feed
finds the run through the log folder the launcher records it in, and each
frame is checked against what the agents themselves logged: the joints the
viewer holds — and the arm drawn in the scene — are exactly those of an
EDP message with that sequence number, they change as the arm moves, and
every behaviour an agent switched to was shown.
"""

import base64
import json
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import yaml

from manipla.agents.messages import Heartbeat, Report, Wrench, decode, encode
from manipla.cli import main

from .conftest import EXAMPLES

SYSTEM = EXAMPLES / "agents" / "supervised_arm.yaml"
SPEED = 0.2  # rad/s the ECP ramps at (the shipped file: 0.5)


def logged(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


@pytest.fixture(scope="module")
def watched(tmp_path_factory):
    """(frames the viewer showed, the logs of the run, the feed and its state after the run)."""
    from manipla.agents.launcher import run_zenoh
    from manipla.view.live import open_live

    folder = tmp_path_factory.mktemp("live")
    log_dir, system = folder / "logs", folder / SYSTEM.name
    spec = yaml.safe_load(SYSTEM.read_text())
    ecp = next(a for a in spec["agents"] if a["name"] == "ecp1")
    ecp["args"]["speed"] = SPEED  # the arm moves for most of the short run, not just its first second
    system.write_text(yaml.safe_dump(spec))
    viewer = open_live(system, log_dir, port=0)  # what `manipla view --live` serves, before the run starts
    feed, scene = viewer.feed, viewer.scene
    world = scene.world.scene
    arm = world.arm("edp1")
    frames = []

    def frame(state, status):
        scene.show(state, status)
        with state.lock:
            joints = state.joints.get("edp1")
            agents = {n: (a.state, a.behaviour) for n, a in state.agents.items()}
        transport, reach = feed.transport, feed.reach
        declared = (
            None
            if transport is None
            else (len(transport._publishers), len(transport._tokens), len(transport._queryables))
        )
        frames.append(
            {
                "status": status,
                "agents": agents,
                "declared": declared,
                "panel": scene.panel.content,
                "endpoints": None if reach is None else (reach.settings.listen, reach.settings.connect),
                "joints": None if joints is None else (joints.seq, joints.q.copy()),
                "drawn": world.data.qpos[arm.qpos].copy(),
                "tool": world.data.site_xpos[arm.tool_site].copy(),
            }
        )

    feed.on_frame = frame
    codes = {}
    run = threading.Thread(
        target=lambda: codes.update(run_zenoh(system, duration=3.5, log_dir=log_dir, status=lambda _: None))
    )
    run.start()
    try:
        assert viewer.url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(viewer.url, timeout=10) as response:  # the page is served meanwhile
            assert response.status == 200 and b"<html" in response.read(2000)
        run.join(timeout=30)
        time.sleep(0.6)  # the feed sees the run's record go
    finally:
        viewer.close()
    assert codes == {"mp": 0, "ecp1": 0, "edp1": 0}
    logs = {n: logged(log_dir / f"{n}.jsonl") for n in codes}
    return frames, logs, feed, feed.state


def test_the_arm_moves_as_the_edp_reported_it(watched):
    frames, logs, _, _ = watched
    published = {}
    for e in logs["edp1"]:
        if e["kind"] == "message" and e["topic"] == "edp1/state":
            published[e["seq"]] = np.asarray(decode(base64.b64decode(e["data"]))[1].q)
    shown = [f for f in frames if f["joints"] is not None]
    assert len(shown) > 10, "the viewer held the EDP's joints for a good part of the run"
    for f in shown:
        seq, q = f["joints"]
        assert np.array_equal(q, published[seq]), f"joints of message #{seq} differ from the EDP's"
        assert np.array_equal(f["drawn"], q), "the drawn arm stands where the EDP said"
    assert len({f["joints"][1].tobytes() for f in shown}) > 10, "the joints changed over time"
    assert np.linalg.norm(shown[-1]["tool"] - shown[0]["tool"]) > 0.05, "the drawn tool moved"
    assert shown[-1]["joints"][0] == max(published), "the last state shown is the EDP's last"


def test_every_behaviour_an_agent_switched_to_was_shown(watched):
    frames, logs, _, state = watched
    for agent, entries in logs.items():
        switches = [e for e in entries if e["kind"] == "switch" and e["agent"] == agent]
        end = next(e["t"] for e in entries if e["kind"] == "lifecycle" and e["after"] == "finalized")
        lasted = {
            e["after"]: (later["t"] if later else end) - e["t"]
            for e in switches
            for later in [next((x for x in switches if x["t"] > e["t"]), None)]
        }
        # heartbeats go every 50 ms: a behaviour left within a few of them (the ECP's hold, reached
        # just as the run ends) may never be in one
        switched = {b for b, held in lasted.items() if held >= 0.25}
        seen = {f["agents"][agent][1] for f in frames}
        assert switched and switched <= seen, (agent, lasted, seen)
        assert any(f["agents"][agent][0] == "active" for f in frames)
    panels = [f["panel"] for f in frames]  # what the page's panel was sent
    assert any("- ecp1 (ECP): active, ramp" in p and "edp1 joints: " in p for p in panels)
    text = state.text()
    for agent, role in (("mp", "MP"), ("ecp1", "ECP"), ("edp1", "EDP")):
        assert f"- {agent} ({role}): finalized, -" in text  # each said goodbye as the run ended
    assert "edp1 joints: " in text


def test_it_found_the_run_through_the_log_folder_listened_nowhere_and_published_nothing(watched):
    frames, _, feed, _ = watched
    statuses = [f["status"] for f in frames]
    assert statuses[0].startswith("no run in "), statuses[0]  # started before the run: it waited
    attached = [f for f in frames if f["status"].startswith("attached to the run recorded in ")]
    assert attached and statuses[-1].startswith("the run has ended; showing its last state")
    assert {f["declared"] for f in attached} == {(0, 0, 0)}  # no publisher, token or queryable: read-only
    for listen, connect in {f["endpoints"] for f in attached}:
        assert listen == () and len(connect) == 4  # the launcher's session and each of the three groups'
        assert all(e.startswith("tcp/127.0.0.1:") for e in connect)


def test_the_panel_shows_reports_and_wrenches_and_refuses_a_forged_sender():
    from manipla.view.live import LiveState

    state = LiveState({"mp": "MP", "force2": "VSP"})
    assert state.handle(encode("force2", "force2/wrench", 1, 1.0, Wrench([0.0, 0.0, -20.0], [0.0, 0.1, 0.0])), "force2")
    assert state.handle(
        encode("mp", "report/mp", 1, 2.0, Report("task", "done", "pushed", {"peak_force_N": 20.5})), "mp"
    )
    assert state.handle(encode("mp", "heartbeat/mp", 2, 2.0, Heartbeat("active", "coordinate")), "mp")
    assert not state.handle(encode("mp", "heartbeat/mp", 2, 2.0, Heartbeat("active", "other")), "mp")  # stale
    assert not state.handle(encode("mp", "heartbeat/mp", 3, 2.0, Heartbeat("active", "forged")), "force2")
    assert not state.handle(b"\x93garbage", "mp")
    text = state.text()
    assert "force2/wrench: force 20.00 N (0.00, 0.00, -20.00), torque 0.100 N·m" in text
    assert "- mp: task done — pushed (peak_force_N 20.5)" in text
    assert "- mp (MP): active, coordinate" in text and "forged" not in text
    assert "- force2 (VSP): not heard yet, -" in text and state.refused == 2
    state.lost("mp")
    assert "- mp (MP): gone (its process's session closed), coordinate" in state.text()


def refused(argv, capsys) -> str:
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert "Traceback" not in err and out == ""
    return err


def test_a_missing_or_invalid_system_file_is_refused(tmp_path, capsys):
    missing = tmp_path / "missing.yaml"
    assert refused(["view", "--live", str(missing)], capsys) == f"error: --live: {missing}: system file not found\n"
    bad = tmp_path / "bad.yaml"
    bad.write_text("agents: []\n")
    assert refused(["view", "--live", str(bad)], capsys) == "error: --live: agents: must be a non-empty list\n"
    bad.write_text(SYSTEM.read_text() + "world: {arms: [{name: edp1, colour: red}]}\n")
    assert refused(["view", "--live", str(bad)], capsys).startswith(
        "error: --live: world.arms[0]: unknown field(s) ['colour'] in 'edp1'"
    )
    assert refused(["view", "--live", str(SYSTEM), str(SYSTEM)], capsys).startswith(
        "error: --live: give a system file to attach to or FILE to view, not both"
    )
    assert (
        refused(["view"], capsys)
        == "error: FILE: give a plan or run log to view, or --live SYSTEM_FILE for a running system\n"
    )


def test_a_recorded_run_of_another_system_is_not_attached_to(tmp_path):
    from manipla.agents.launcher import load_system
    from manipla.agents.status import save_settings
    from manipla.agents.zenoh_settings import ZenohSettings
    from manipla.view.live import find_run

    data = load_system(SYSTEM)
    assert find_run(SYSTEM, data, tmp_path)[1].startswith(f"no run in {tmp_path} (no zenoh.json)")
    settings = ZenohSettings().sessions(lambda: 7447, ["mp"]).operator
    other = EXAMPLES / "agents" / "dual_arm_push.yaml"
    save_settings(settings, tmp_path, system=other)
    reach, why = find_run(SYSTEM, data, tmp_path)
    assert reach is None and why.startswith(f"{tmp_path / 'zenoh.json'} is a run of {other.resolve()}, not of")
    save_settings(settings, tmp_path, system=SYSTEM)
    reach, why = find_run(SYSTEM, data, tmp_path)
    assert reach.settings.listen == () and reach.settings.connect == settings.connect
    assert why == f"the run recorded in {tmp_path / 'zenoh.json'}"
