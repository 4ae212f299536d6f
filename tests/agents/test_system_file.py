"""Bad system files and run options: each refused with a message naming the field."""

import re

import pytest

from manipla.agents import Role
from manipla.agents.agent import Agent
from manipla.agents.kernels import joint_mover
from manipla.agents.launcher import SystemFileError, load_system
from manipla.agents.realtime import RealtimeRunner
from manipla.agents.transport import InProcessBus

GOOD_AGENT = "{name: a, role: ECP, kernel: 'manipla.agents.kernels:joint_mover'}"


@pytest.mark.parametrize(
    "text, says",
    [
        ("- just\n- a list\n", "(top level): a system file is a mapping"),
        ("agents: [\n", "not valid YAML"),
        ("agents: [1]\n", "agents[0]: must be a mapping"),
        ("agents: [{name: a, role: ECP}]\n", "agents[0]: has no 'kernel'"),
        ("agents: [{name: a, role: ECP, kernel: 5}]\n", "agents[0].kernel: must be 'module:function'"),
        ("agents: [{name: a, role: ECP, kernel: nocolon}]\n", "agents[0].kernel: must be 'module:function'"),
        ("agents: [{name: a, role: BOSS, kernel: 'm:f'}]\n", "agents[0].role: 'BOSS' is not one of"),
        ("agents: [{name: 'a/b', role: ECP, kernel: 'm:f'}]\n", "agents[0].name: must be letters"),
        ("agents: [{name: 7, role: ECP, kernel: 'm:f'}]\n", "agents[0].name: must be letters"),
        ("agents: [{name: a, role: ECP, kernel: 'm:f', args: [1]}]\n", "agents[0].args: must be a mapping"),
        ("agents: [{name: a, role: ECP, kernel: 'm:f', period_s: 0}]\n", "agents[0].period_s: must be a positive"),
        ("agents: [{name: a, role: ECP, kernel: 'm:f', period_s: 0.0015}]\n", "not a whole multiple of the cycle"),
        ("cycle_s: 0\nagents: [" + GOOD_AGENT + "]\n", "cycle_s: must be a positive number"),
        ("cycle_s: -0.001\nagents: [" + GOOD_AGENT + "]\n", "cycle_s: must be a positive number"),
        ("cycle_s: fast\nagents: [" + GOOD_AGENT + "]\n", "cycle_s: must be a positive number"),
        ("cycle_s: .inf\nagents: [" + GOOD_AGENT + "]\n", "cycle_s: must be a positive number"),
        ("agents: [" + GOOD_AGENT + ", " + GOOD_AGENT + "]\n", "agents[1].name: agent names must be unique"),
        ("agents: [{name: '-x', role: ECP, kernel: 'm:f'}]\n", "agents[0].name: must be letters"),
        ("agents: [{name: a, role: ECP, kernel: 'm:f', process: '../escape'}]\n", "agents[0].process: must be letters"),
        ("agents: [{name: a, role: ECP, kernel: 'm:f', process: ''}]\n", "agents[0].process: must be letters"),
        ("agents: [" + GOOD_AGENT + "]\nagents: [" + GOOD_AGENT + "]\n", "the key 'agents' is given twice (line 2)"),
        ("agents: [" + GOOD_AGENT + "]\nagent_count: 1\n", "(top level): unknown field(s) ['agent_count']"),
        ("agents: [{name: a, role: ECP, kernel: 'm:f', colour: red}]\n", "agents[0]: unknown field(s) ['colour']"),
        (
            "agents: [{name: a, role: ECP, kernel: 'm:f', period_s: 1e300}]\n",
            "agents[0].period_s: 1e+300 s is longer than 10.0 s",
        ),
        ("agents: [{name: a, role: ECP, kernel: 'm:f', startup_s: soon}]\n", "agents[0].startup_s: must be a positive"),
        (
            "agents: [{name: a, role: ECP, kernel: 'm:f', startup_s: 1e6}]\n",
            "agents[0].startup_s: 1e6 s is longer than 600 s",
        ),
        ("cycle_s: 1e-9\nagents: [" + GOOD_AGENT + "]\n", "cycle_s: 1e-09 s is outside 1e-05..1.0 s"),
        ("time_scale: 200\nagents: [" + GOOD_AGENT + "]\n", "time_scale: 200.0 is more than 100"),
        ("time_scale: 0\nagents: [" + GOOD_AGENT + "]\n", "time_scale: must be a positive number"),
        ("agents: &a [*a]\n", "not valid YAML (an alias refers to the list or mapping it is in)"),
        ("agents: [{name: a, role: ECP, kernel: 'm:f', args: &a {x: *a}}]\n", "an alias refers to the list or mapping"),
        (
            "x: &x [1, 2]\nagents: [{name: a, role: ECP, kernel: 'm:f', args: {v: ["
            + ", ".join(["*x"] * 70)
            + "]}}]\n",
            "more than 64 aliases",
        ),
    ],
)
def test_a_bad_system_file_is_refused_with_the_field_named(tmp_path, text, says):
    path = tmp_path / "system.yaml"
    path.write_text(text)
    with pytest.raises(SystemFileError, match=re.escape(says)):
        load_system(path)


def test_a_good_system_file_with_a_slower_agent_loads(tmp_path):
    path = tmp_path / "system.yaml"
    path.write_text("cycle_s: 0.002\nagents: [{name: a, role: ECP, kernel: 'm:f', period_s: 0.01}]\n")
    assert load_system(path)["agents"][0]["period_s"] == 0.01


def test_seconds_written_without_a_dot_are_numbers_too(tmp_path):
    path = tmp_path / "system.yaml"  # YAML reads 2e-3 as a string
    path.write_text("cycle_s: 2e-3\nagents: [{name: a, role: ECP, kernel: 'm:f', period_s: 1e-2, process: cell-1}]\n")
    assert load_system(path)["cycle_s"] == "2e-3"


def test_a_kernel_names_message_classes_for_its_topics():
    from manipla.agents import Command, JointState, Kernel

    kernel = Kernel([], subscriptions={"a": JointState, "b": [Command, JointState]})
    assert kernel.expected("a") == (JointState,) and kernel.expected("b") == (Command, JointState)
    assert kernel.expected("heartbeat/x") is not None and kernel.expected("c") is None
    with pytest.raises(TypeError, match="subscription 'a': give the Message class"):
        Kernel([], subscriptions={"a": "JointState"})


@pytest.mark.parametrize(
    "cycle, period, says", [(0.002, 0.003, "not a multiple"), (0.0, 0.001, "positive"), (-0.001, 0.001, "positive")]
)
def test_the_wall_clock_runner_refuses_what_the_lock_stepped_system_refuses(cycle, period, says):
    agent = Agent("ecp1", Role.ECP, joint_mover("edp1", [0.0] * 6), period=period)
    with pytest.raises(ValueError, match=says):
        RealtimeRunner([agent], InProcessBus(), cycle=cycle)


@pytest.mark.parametrize("scale", [0.0, -0.5, 150.0, float("nan")])
def test_the_wall_clock_runner_refuses_a_time_scale_outside_0_to_100(scale):
    agent = Agent("ecp1", Role.ECP, joint_mover("edp1", [0.0] * 6), period=0.001)
    with pytest.raises(ValueError, match="time scale must be in"):
        RealtimeRunner([agent], InProcessBus(), cycle=0.001, time_scale=scale)


def test_a_scaled_runner_ticks_its_agents_on_the_scaled_clock():
    """At time_scale 0.5, 0.1 s of the agents' clock takes 0.2 s of wall time, and the stamps the
    agents see are half the host's clock."""
    import time

    agent = Agent("ecp1", Role.ECP, joint_mover("edp1", [0.0] * 6), period=0.01)
    runner = RealtimeRunner([agent], InProcessBus(), cycle=0.01, time_scale=0.5)
    runner.start()
    before = time.perf_counter()
    runner.run(0.1)
    elapsed = time.perf_counter() - before
    assert 0.19 <= elapsed < 1.0
    assert abs(agent.ctx.now - 0.5 * time.time()) < 0.05


@pytest.mark.wall_clock  # a real-time loop against the wall clock: beside the workers it once took 0.316 s
def test_a_faster_clock_runs_ahead_of_the_wall_clock_and_takes_its_own_stamps():
    """At time_scale 4, 0.4 s of the agents' clock takes 0.1 s of wall time, and a message stamped on
    that clock (four times the host's) is taken, not refused as stamped in the future."""
    import time

    from manipla.agents.messages import Command, encode

    agent = Agent("ecp1", Role.ECP, joint_mover("edp1", [0.0] * 6), period=0.01)
    runner = RealtimeRunner([agent], InProcessBus(), cycle=0.01, time_scale=4.0)
    runner.start()
    before = time.perf_counter()
    runner.run(0.4)
    elapsed = time.perf_counter() - before
    assert 0.095 <= elapsed < 0.3
    assert abs(agent.ctx.now - 4.0 * time.time()) < 0.2
    assert agent.receive(encode("mp", "ecp/command", 1, runner.clock(), Command("go")))


@pytest.mark.parametrize("duration", ["0", "-1", "inf", "nan"])
def test_a_bad_duration_is_refused(capsys, tmp_path, duration):
    from manipla.cli import main

    path = tmp_path / "system.yaml"
    path.write_text("agents: [" + GOOD_AGENT + "]\n")
    assert main(["agents", "run", str(path), "--duration", duration, "--log-dir", str(tmp_path / "l")]) == 2
    assert "--duration must be a positive number of seconds" in capsys.readouterr().err


@pytest.mark.parametrize(
    "kernel, args, says",
    [
        ("subprocess:run", {}, "'subprocess:run' is not a kernel factory"),
        ("..kernels:x", {}, "is not 'package.module:function'"),
        (
            "manipla.agents.kernels:supervisor",
            {"watch": ["x"], "deadline": "soon"},
            "args.deadline must be a finite number",
        ),
        (
            "manipla.agents.kernels:joint_mover",
            {"edp": "e", "goal": [0.0], "speed": float("nan")},
            "args.speed must be a finite number",
        ),
    ],
)
def test_only_registered_kernel_factories_with_sound_arguments_are_built(kernel, args, says):
    from manipla.agents.launcher import build_agent

    with pytest.raises(SystemFileError, match=re.escape(says)):
        build_agent({"name": "a", "role": "MP", "kernel": kernel, "args": args})


def test_agents_in_processes_give_their_peers_longer_to_start_unless_the_file_says():
    from manipla.agents.launcher import PROCESS_STARTUP, build_agent

    spec = {
        "name": "a",
        "role": "ECP",
        "kernel": "manipla.agents.kernels:joint_mover",
        "args": {"edp": "e", "goal": [0.0], "speed": 1.0},
    }
    assert build_agent(spec).kernel.startup == 5.0  # in one process all start at once
    assert build_agent(spec, wall_clock=True).kernel.startup == PROCESS_STARTUP
    assert build_agent({**spec, "startup_s": 2.0}, wall_clock=True).kernel.startup == 2.0
