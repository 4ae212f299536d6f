import os
import threading
import time

import pytest

from manipla.agents import Role
from manipla.agents.agent import Agent
from manipla.agents.kernels import joint_mover
from manipla.agents.launcher import SystemFileError, load_system
from manipla.agents.realtime import RealtimeRunner
from manipla.agents.runlog import RunLog
from manipla.agents.scheduling import RealtimeScheduling, thread_ids
from manipla.agents.transport import InProcessBus
from manipla.agents.wake_latency import DEVICE, WakeLatency, current

REFUSED = "normal (real-time scheduling refused"


def test_the_runner_asks_for_real_time_scheduling_and_restores_the_old_policy():
    before = os.sched_getscheduler(0)
    agent = Agent("ecp1", Role.ECP, joint_mover("edp1", [0.0] * 6), period=0.002)
    runner = RealtimeRunner([agent], InProcessBus(), cycle=0.002, realtime_priority=True)
    runner.start()
    runner.run(0.05)
    assert runner.scheduling == "SCHED_FIFO 50" or runner.scheduling.startswith(REFUSED)
    assert len(runner.lateness) + runner.skipped == 25  # every cycle run, or skipped after an overrun
    assert os.sched_getscheduler(0) == before


def test_every_thread_of_the_process_runs_fifo_inside_and_goes_back_after():
    stop = threading.Event()
    started_before = threading.Thread(target=stop.wait)
    started_before.start()
    started_inside: list[threading.Thread] = []
    try:
        before = {tid: os.sched_getscheduler(tid) for tid in thread_ids()}
        with RealtimeScheduling() as realtime:
            inside = {tid: os.sched_getscheduler(tid) for tid in thread_ids()}
            started_inside.append(threading.Thread(target=stop.wait))
            started_inside[0].start()
            late = started_inside[0].native_id
            late_policy = os.sched_getscheduler(late)
        if realtime.status.startswith(REFUSED):
            assert inside == before
        else:
            assert realtime.status == "SCHED_FIFO 50"
            assert set(inside.values()) == {os.SCHED_FIFO} and len(inside) >= 2
            assert late_policy == os.SCHED_FIFO  # inherited from the thread that started it
        after = {tid: os.sched_getscheduler(tid) for tid in before}
        assert after == before
        assert os.sched_getscheduler(late) == before[os.getpid()]
    finally:
        stop.set()
        for t in [started_before, *started_inside]:
            t.join()


PERMITTED = os.access(DEVICE, os.W_OK)  # where it is not, the hold must say so


def test_the_wake_latency_is_held_while_the_context_lasts_and_released_after():
    before = current()
    with WakeLatency(7) as hold:
        during = current()
    if PERMITTED:
        assert hold.status == "held at 7 µs"
        assert during is not None and before is not None and during <= min(7, before)
    else:
        assert hold.status.startswith("not held") and during == before
    assert current() == before
    assert not hold.held


def test_a_wake_latency_that_cannot_be_held_says_why_and_changes_nothing(tmp_path, caplog):
    with WakeLatency(0, device=tmp_path / "no-such-device") as hold:
        assert not hold.held
    assert hold.status.startswith("not held") and "No such file" in hold.status
    assert [r.getMessage() for r in caplog.records if r.name == "manipla.agents.wake_latency"] == [
        f"wake latency: {hold.status}"
    ]


@pytest.mark.parametrize("bad", [-1, 1.5, True, "0", 2**31])
def test_a_bad_wake_latency_is_rejected(bad):
    with pytest.raises(ValueError, match="whole number of microseconds"):
        WakeLatency(bad)


def test_the_runner_holds_the_wake_latency_only_while_it_runs():
    before = current()
    seen = []
    agent = Agent("ecp1", Role.ECP, joint_mover("edp1", [0.0] * 6), period=0.002)
    runner = RealtimeRunner([agent], InProcessBus(), cycle=0.002, wake_latency_us=0)
    runner.start()
    runner.run(0.02, until=lambda r: seen.append(current()) is not None)
    assert seen
    if PERMITTED:
        assert runner.wake_latency.status == "held at 0 µs"
    else:
        assert runner.wake_latency.status.startswith("not held")
    assert seen[0] == (0 if PERMITTED else before)
    assert current() == before


@pytest.mark.parametrize(
    "text, field",
    [
        ("realtime_priority: maybe", "realtime_priority"),
        ("wake_latency_us: -5", "wake_latency_us"),
        ("wake_latency_us: fast", "wake_latency_us"),
        ("wake_latency_us: true", "wake_latency_us"),
        ("wake_latency_us: 2.5", "wake_latency_us"),
        ("wake_latency_us: 3000000000", "from 0 to 2147483647"),
    ],
)
def test_a_bad_realtime_setting_is_rejected(tmp_path, text, field):
    bad = tmp_path / "s.yaml"
    bad.write_text(f"{text}\nagents: [{{name: a, role: ECP, kernel: 'm:f'}}]\n")
    with pytest.raises(SystemFileError, match=field):
        load_system(bad)


def test_a_good_wake_latency_setting_is_accepted(tmp_path):
    good = tmp_path / "s.yaml"
    good.write_text("wake_latency_us: 0\nrealtime_priority: true\nagents: [{name: a, role: ECP, kernel: 'm:f'}]\n")
    assert load_system(good)["wake_latency_us"] == 0


class SlowWorld:
    """A world whose every 10th step takes 5 ms: the loop's 2 ms cycle overruns."""

    def __init__(self):
        self.steps = 0

    def step(self, dt: float) -> None:
        self.steps += 1
        if self.steps % 10 == 0:
            time.sleep(0.005)


def test_a_loop_that_overran_skips_the_periods_it_missed_and_logs_it():
    agent = Agent("ecp1", Role.ECP, joint_mover("edp1", [0.0] * 6), period=0.002)
    log = RunLog()
    world = SlowWorld()
    runner = RealtimeRunner([agent], InProcessBus(), cycle=0.002, worlds=[world], log=log)
    runner.start()
    runner.run(0.2)
    assert runner.skipped >= 9  # ≥ 2 cycles missed at each of the slow steps
    assert len(runner.lateness) + runner.skipped == 100
    assert world.steps == len(runner.lateness)  # skipped cycles are not run late, back to back
    assert max(runner.lateness) < 0.0025  # so no cycle starts much over a period late
    overruns = [e for e in log.entries if e["kind"] == "overrun"]
    assert overruns and overruns[0]["skipped"] >= 1 and overruns[0]["worst_ms"] >= 2.0


class TimedSlowWorld(SlowWorld):
    """A SlowWorld that adds up the time it was stepped by."""

    def __init__(self):
        super().__init__()
        self.time = 0.0

    def step(self, dt: float) -> None:
        self.time += dt
        super().step(dt)


def test_a_world_that_keeps_time_steps_the_cycles_an_overrun_skipped():
    """Agents in other processes read the clock, not this world: with worlds_keep_time its time
    keeps up with the cycles run and skipped, instead of falling behind by every overrun."""
    agent = Agent("ecp1", Role.ECP, joint_mover("edp1", [0.0] * 6), period=0.002)
    world = TimedSlowWorld()
    runner = RealtimeRunner([agent], InProcessBus(), cycle=0.002, worlds=[world], worlds_keep_time=True)
    runner.start()
    runner.run(0.2)
    assert runner.skipped >= 9
    assert runner.caught_up >= runner.skipped - 3  # all but an overrun past the run's end
    assert world.time == pytest.approx(0.002 * (len(runner.lateness) + runner.caught_up))


class StallingWorld(SlowWorld):
    """A SlowWorld that, at its 40th step, stalls 0.15 s (as a stopped and continued process does)."""

    def step(self, dt: float) -> None:
        super().step(dt)
        if self.steps == 40:
            time.sleep(0.15)


def test_a_stall_is_logged_at_once_even_within_a_second_of_the_last_overrun_entry():
    agent = Agent("ecp1", Role.ECP, joint_mover("edp1", [0.0] * 6), period=0.002)
    log = RunLog()
    runner = RealtimeRunner([agent], InProcessBus(), cycle=0.002, worlds=[StallingWorld()], log=log)
    runner.start()
    runner.run(0.4)
    overruns = [e for e in log.entries if e["kind"] == "overrun"]
    assert len(overruns) >= 2 and overruns[1]["t"] - overruns[0]["t"] < 1.0
    assert max(e["worst_ms"] for e in overruns) >= 150
    assert sum(e["skipped"] for e in overruns) >= 0.15 / 0.002
