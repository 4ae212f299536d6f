import os

import pytest

from manipla.agents import Role
from manipla.agents.agent import Agent
from manipla.agents.kernels import joint_mover
from manipla.agents.launcher import SystemFileError, load_system
from manipla.agents.realtime import RealtimeRunner
from manipla.agents.transport import InProcessBus


def test_the_runner_asks_for_real_time_scheduling_and_restores_the_old_policy():
    before = os.sched_getscheduler(0)
    agent = Agent("ecp1", Role.ECP, joint_mover("edp1", [0.0] * 6), period=0.002)
    runner = RealtimeRunner([agent], InProcessBus(), cycle=0.002, realtime_priority=True)
    runner.start()
    runner.run(0.05)
    assert runner.scheduling == "SCHED_FIFO 50" or runner.scheduling.startswith("normal (real-time scheduling refused")
    assert len(runner.lateness) == 25
    assert os.sched_getscheduler(0) == before


def test_a_bad_realtime_setting_is_rejected(tmp_path):
    bad = tmp_path / "s.yaml"
    bad.write_text("realtime_priority: maybe\nagents: [{name: a, role: ECP, kernel: joint_mover}]\n")
    with pytest.raises(SystemFileError, match="realtime_priority"):
        load_system(bad)
