"""Virtual sensors: the force VSP reports the simulated wrist sensor; the demo's force comes through it."""

import numpy as np
import pytest

from manipla.agents import Agent, Role, System, decode
from manipla.agents.launcher import build_system, build_world, run_in_process
from manipla.agents.vsp import camera_vsp, force_vsp
from manipla.sim import FORCE, POSITION, TaskFrameCommand, wrist_wrench

from .demo import demo


def test_the_force_vsp_publishes_what_the_wrist_sensor_reads():
    world = build_world(demo())
    world.scene.set_joints("edp2", [0.0, np.pi / 2, -np.pi / 2, 0.0, 0.0])  # tool down, 5 cm above the block
    driver = world.driver("edp2")
    pose = driver.state().tool_pose
    driver.task(
        TaskFrameCommand(
            frame=pose,
            selection=(POSITION,) * 2 + (FORCE,) + (POSITION,) * 3,
            target_pose=pose,
            target_wrench=[0, 0, 20.0, 0, 0, 0],
        )
    )
    vsp = Agent("force2", Role.VSP, force_vsp("force2", "edp2", world=world), period=0.002)
    system = System([vsp], cycle=0.002, worlds=[world])
    got = []
    system.bus.subscribe("force2/wrench", lambda data: got.append(decode(data)))
    system.start()
    expected = []
    for _ in range(400):  # 0.8 s: free motion, contact, the force loop settling
        scene = world.scene
        expected.append((scene.time, wrist_wrench(scene.model, scene.data, scene.arm("edp2"))))
        system.run(0.002)
    assert len(got) == len(expected)
    for (envelope, wrench), (t, reading) in zip(got, expected):
        assert envelope.stamp == pytest.approx(t)  # stamped with the instant the sensor was read
        np.testing.assert_allclose([*wrench.force, *wrench.torque], reading, atol=1e-12)
    assert got[-1][1].force[2] > 10.0  # in contact by the end: a real reading, not zeros


def test_the_demo_takes_its_force_feedback_from_the_vsp():
    system = run_in_process(demo(), duration=3.0)
    ecp2 = system.agents["ecp2"]
    envelope, wrench = ecp2.ctx.inputs["force2/wrench"]
    assert envelope.sender == "force2" and abs(wrench.force[2] - 20.0) < 1.0
    topics = {e["topic"] for e in system.log.of_kind("message")}
    assert "force2/wrench" in topics and not any(t.endswith("/wrench") and t != "force2/wrench" for t in topics)
    assert ("mp", "finished") in {(e["agent"], e["after"]) for e in system.log.of_kind("switch")}


def test_without_the_vsp_the_push_cannot_finish_and_the_mp_goes_safe():
    system = build_system(demo())
    system.start()
    system.run(0.85, until=lambda s: s.agents["mp"].behaviour == "push")
    system.kill("force2")
    system.run(1.5)
    assert system.agents["ecp2"].behaviour == "push"  # still waiting for a force reading that never comes
    faults = [e for e in system.log.of_kind("fault") if e.get("peer") == "force2"]
    assert faults and system.agents["mp"].behaviour == "safe"


def test_both_arms_push_the_common_block_each_with_its_own_sensor():
    data = demo(
        ecp1={"push_force": 20.0, "push_axis": 2, "force_topic": "force1/wrench"},
        mp={"pusher": ["ecp1", "ecp2"], "watch": ["ecp1", "ecp2", "edp1", "edp2", "force1", "force2"]},
    )
    force1 = next(a for a in data["agents"] if a["name"] == "force2").copy()
    data["agents"].append({**force1, "name": "force1", "args": {"me": "force1", "arm": "edp1"}})
    system = run_in_process(data, duration=3.0)
    reports = {e["sender"] for e in system.log.of_kind("message") if e["topic"].startswith("report/ecp")}
    assert reports == {"ecp1", "ecp2"}
    for ecp, topic in (("ecp1", "force1/wrench"), ("ecp2", "force2/wrench")):
        assert abs(system.agents[ecp].ctx.latest(topic).force[2] - 20.0) < 1.0
    assert system.agents["mp"].behaviour == "finished" and not system.log.of_kind("fault")


def test_the_camera_vsp_publishes_frames_at_its_rate():
    world = build_world(demo())
    kernel = camera_vsp("camera", world=world, width=80, height=60)
    if kernel.behaviours[0].name == "unavailable":
        pytest.skip(f"offscreen rendering unavailable: {kernel.behaviours[0].reason}")
    camera = Agent("camera", Role.VSP, kernel, period=0.1)
    system = System([camera], cycle=0.002, worlds=[world])
    frames = []
    system.bus.subscribe("camera/image", lambda data: frames.append(decode(data)))
    system.start()
    system.run(0.5)
    assert [round(e.stamp, 3) for e, _ in frames] == [0.0, 0.1, 0.2, 0.3, 0.4]
    image = frames[0][1]
    assert (image.width, image.height, image.encoding) == (80, 60, "rgb8") and len(image.data) == 80 * 60 * 3
    pixels = np.frombuffer(image.data, np.uint8).reshape(60, 80, 3)
    assert pixels.std() > 5  # a picture of the cell, not a blank frame


def test_a_camera_on_its_own_thread_draws_the_state_it_was_handed_and_holds_no_one_up():
    import time

    import mujoco

    from manipla.sim import RenderingUnavailable
    from manipla.sim.render_thread import InlineRender, RenderThread

    world = build_world(demo())
    try:
        threaded = RenderThread(world.scene.model, 80, 60, "overview")
    except RenderingUnavailable as exc:
        pytest.skip(f"offscreen rendering unavailable: {exc}")
    inline = InlineRender(world.scene.model, 80, 60, "overview")
    data = world.scene.data
    data.qpos[:5] += 0.4
    mujoco.mj_forward(world.scene.model, data)
    handed = mujoco.MjData(world.scene.model)
    mujoco.mj_copyData(handed, world.scene.model, data)
    started = time.perf_counter()
    assert threaded.submit(data)
    handing_over = time.perf_counter() - started
    data.qpos[:5] -= 0.8  # the loop goes on changing the world while the frame is drawn
    mujoco.mj_forward(world.scene.model, data)
    frame, deadline = None, time.time() + 30
    while frame is None and time.time() < deadline:
        frame = threaded.take()
        time.sleep(0.005)
    started = time.perf_counter()
    inline.submit(handed)
    drawing = time.perf_counter() - started
    expected = inline.take()
    assert frame is not None and np.array_equal(frame, expected)  # the state handed over, not the later one
    assert threaded.take() is None  # each frame is taken once
    assert handing_over < drawing / 5  # the caller waits for a copy of the state, not for a frame
    threaded.close()
    inline.close()
