"""Agent shell, lifecycle, behaviours, in-process determinism, faults."""

from dataclasses import dataclass

import msgspec
import pytest

from manipla.agents import (
    DONE,
    Agent,
    Command,
    Context,
    IllegalTransition,
    JointState,
    JointTarget,
    Kernel,
    Report,
    Role,
    State,
    System,
    encode,
)


@dataclass
class Ramp:
    """ECP behaviour: send joint targets moving towards a goal; done when the EDP is there."""

    goal: float
    name: str = "ramp"

    def initialise(self, ctx: Context) -> None:
        ctx.memory["target"] = 0.0

    def step(self, ctx):
        ctx.memory["target"] = min(self.goal, ctx.memory["target"] + 0.5 * ctx.period)
        return [("edp/target", JointTarget([ctx.memory["target"]]))]

    def terminal(self, ctx):
        state = ctx.latest("edp/state")
        return "hold" if state is not None and abs(state.q[0] - self.goal) < 1e-9 else None


@dataclass
class Hold:
    name: str = "hold"

    def initialise(self, ctx):
        ctx.memory["held_at"] = ctx.now

    def step(self, ctx):
        return []

    def terminal(self, ctx):
        return DONE if ctx.now - ctx.memory["held_at"] >= 0.01 else None


@dataclass
class Follow:
    """EDP behaviour: a joint that follows its target at most 1 rad/s (kinematic model)."""

    name: str = "follow"

    def initialise(self, ctx):
        ctx.memory["q"] = 0.0

    def step(self, ctx):
        target = ctx.latest("edp/target")
        if target is not None:
            dq = max(-ctx.period, min(ctx.period, target.q[0] - ctx.memory["q"]))
            ctx.memory["q"] += dq
        return [("edp/state", JointState([ctx.memory["q"]], [0.0]))]

    def terminal(self, ctx):
        return None


@dataclass
class Supervise:
    """MP behaviour: watch; 'safe' is entered when a peer is lost."""

    name: str = "supervise"

    def initialise(self, ctx):
        pass

    def step(self, ctx):
        return []

    def terminal(self, ctx):
        return None


@dataclass
class Safe:
    name: str = "safe"

    def initialise(self, ctx):
        ctx.memory["safe_since"] = ctx.now

    def step(self, ctx):
        return [("ecp/command", Command("hold"))]

    def terminal(self, ctx):
        return None


def make_system(tmp_path=None, goal=0.05):
    ecp = Agent("ecp", Role.ECP, Kernel([Ramp(goal), Hold()], subscriptions=["edp/state"]), period=0.002)
    edp = Agent("edp", Role.EDP, Kernel([Follow()], subscriptions=["edp/target"]))
    mp = Agent(
        "mp",
        Role.MP,
        Kernel([Supervise(), Safe()], watch={"edp": 0.1, "ecp": 0.1}, on_peer_lost=lambda ctx, peer: "safe"),
    )
    log = None if tmp_path is None else tmp_path / "run.jsonl"
    return System([mp, ecp, edp], cycle=0.001, log_path=log)


def test_lifecycle_transitions_and_illegal_ones():
    agent = Agent("a", Role.VSP, Kernel([Hold()]))
    assert agent.state is State.UNCONFIGURED
    with pytest.raises(IllegalTransition, match="cannot activate from unconfigured"):
        agent.transition("activate")
    from manipla.agents.transport import InProcessBus
    from manipla.agents.runlog import RunLog

    agent.attach(InProcessBus(), RunLog())
    for name, state in [
        ("configure", State.INACTIVE),
        ("activate", State.ACTIVE),
        ("deactivate", State.INACTIVE),
        ("cleanup", State.UNCONFIGURED),
        ("shutdown", State.FINALIZED),
    ]:
        assert agent.transition(name) is state
    with pytest.raises(IllegalTransition):
        agent.transition("configure")
    with pytest.raises(IllegalTransition, match="unknown transition"):
        agent.transition("explode")


def test_behaviours_switch_on_their_terminal_conditions():
    system = make_system()
    system.start()
    system.run(0.2)
    switches = [(e["agent"], e["before"], e["after"]) for e in system.log.of_kind("switch")]
    assert ("ecp", "ramp", "hold") in switches and ("ecp", "hold", DONE) in switches
    ramp_end = next(e["t"] for e in system.log.of_kind("switch") if e["after"] == "hold")
    assert ramp_end >= 0.05  # the EDP moves at most 1 rad/s: 0.05 rad takes ≥ 50 ms
    assert system.agents["edp"].ctx.memory["q"] == pytest.approx(0.05)


def test_the_same_run_twice_writes_the_same_log(tmp_path):
    logs = []
    for k in range(2):
        (tmp_path / str(k)).mkdir()
        system = make_system(tmp_path / str(k))
        system.start()
        system.run(0.1)
        system.stop()
        logs.append((tmp_path / str(k) / "run.jsonl").read_text())
    assert logs[0] == logs[1] and logs[0].count("\n") > 100


def test_a_killed_agent_is_detected_within_its_deadline_and_the_mp_goes_safe():
    system = make_system(goal=10.0)
    system.start()
    system.run(0.2)
    system.kill("edp")
    killed_at = system.now
    system.run(0.3)
    faults = [e for e in system.log.of_kind("fault") if e.get("peer") == "edp"]
    assert len(faults) == 1 and "no heartbeat" in faults[0]["reason"]
    assert killed_at < faults[0]["t"] <= killed_at + 0.1 + system.agents["edp"].heartbeat_period
    assert system.agents["mp"].current.name == "safe"
    assert not [e for e in system.log.of_kind("fault") if e.get("peer") == "ecp"]


def test_bad_messages_are_rejected_with_a_reason_and_nothing_breaks():
    system = make_system()
    system.start()
    edp = system.agents["edp"]
    good = encode("ecp", "edp/target", 10, 0.0, JointTarget([0.01]))
    assert edp.receive(good)
    assert not edp.receive(good)  # the same sequence number again: stale
    assert not edp.receive(b"\x00garbage")
    assert not edp.receive(encode("ecp", "edp/unknown", 11, 0.0, JointTarget([0.0])))
    wrong_body = msgspec.msgpack.encode(
        {
            "sender": "ecp",
            "topic": "edp/target",
            "seq": 12,
            "stamp": 0.0,
            "body": msgspec.Raw(msgspec.msgpack.encode({"type": "Nope"})),
        }
    )
    assert not edp.receive(wrong_body)
    reasons = [e["reason"] for e in system.log.of_kind("rejected")]
    assert any("stale sequence number 10" in r for r in reasons)
    assert any("malformed" in r for r in reasons)
    assert any("not subscribed" in r for r in reasons)
    assert any("bad body" in r for r in reasons)
    system.run(0.1)
    assert edp.state is State.ACTIVE


def test_a_flood_of_bad_messages_is_logged_once_a_second_with_counts():
    system = make_system()
    system.start()
    edp = system.agents["edp"]
    assert edp.receive(encode("replayer", "edp/target", 10**6, 0.0, JointTarget([0.01])))
    for seq in range(1000):  # then its old messages again: every one stale
        assert not edp.receive(encode("replayer", "edp/target", seq, 0.0, JointTarget([0.0])))
    system.run(1.1)  # the agents' clock past the log period
    assert not edp.receive(encode("replayer", "edp/target", 7, 0.0, JointTarget([0.0])))
    assert not edp.receive(encode("spoof", "edp/unknown", 1, 0.0, JointTarget([0.0])))  # another kind: its own entry
    stale = [e for e in system.log.of_kind("rejected") if "stale" in e["reason"] and "replayer" in e["reason"]]
    assert len(stale) == 2 and "repeated" not in stale[0] and stale[1]["repeated"] == 999
    assert any("not subscribed" in e["reason"] for e in system.log.of_kind("rejected"))


def test_a_behaviour_that_raises_is_a_fault_not_a_crash():
    @dataclass
    class Broken:
        name: str = "broken"

        def initialise(self, ctx):
            pass

        def step(self, ctx):
            raise ZeroDivisionError("division by zero")

        def terminal(self, ctx):
            return None

    watcher = Agent("mp", Role.MP, Kernel([Supervise()], subscriptions=["report/*"]))
    broken = Agent("vsp", Role.VSP, Kernel([Broken()]))
    system = System([watcher, broken])
    system.start()
    system.run(0.01)
    assert broken.state is State.INACTIVE
    report = watcher.ctx.latest("report/vsp")
    assert isinstance(report, Report) and report.status == "failed" and "ZeroDivisionError" in report.detail


def test_configuration_errors():
    with pytest.raises(ValueError, match="unique names"):
        Agent("a", Role.ECP, Kernel([Hold(), Hold()]))
    with pytest.raises(ValueError, match="not a multiple of the cycle"):
        System([Agent("a", Role.ECP, Kernel([Hold()]), period=0.0015)], cycle=0.001)
    with pytest.raises(ValueError, match="unique"):
        System([Agent("a", Role.ECP, Kernel([Hold()])), Agent("a", Role.EDP, Kernel([Hold()]))])


def test_a_message_of_the_wrong_type_for_its_topic_is_rejected_and_the_agent_carries_on():
    from manipla.agents import Heartbeat
    from manipla.agents.kernels import joint_mover

    ecp = Agent("ecp1", Role.ECP, joint_mover("edp1", [0.0]), period=0.001)
    system = System([ecp])
    system.start()
    assert not ecp.receive(encode("evil", "edp1/state", 1, 0.0, Heartbeat("active")))
    assert not ecp.receive(encode("evil", "heartbeat/edp1", 1, 0.0, JointState([0.0], [0.0])))
    assert ecp.receive(encode("edp1", "edp1/state", 1, 0.0, JointState([0.0], [0.0])))
    reasons = [e["reason"] for e in system.log.of_kind("rejected")]
    assert "Heartbeat from evil on edp1/state, which carries JointState" in reasons
    assert "JointState from evil on heartbeat/edp1, which carries Heartbeat" in reasons
    system.run(0.05)
    assert ecp.state is State.ACTIVE and not system.log.of_kind("fault")


def test_a_restarted_peer_is_back_and_a_thawed_one_is_not():
    """A lost peer heard again from a new session (System.restart) is back, once; the same session heard
    again (a process that froze and thawed) stays lost: its state is not to be trusted."""
    from manipla.agents.behaviour import Quiet

    @dataclass
    class Wait(Quiet):
        name: str = "wait"

    backs: list[tuple[float, str]] = []

    def peer() -> Agent:
        return Agent("p", Role.EDP, Kernel([Wait()]), period=0.01, heartbeat_period=0.05)

    watcher = Agent(
        "w",
        Role.MP,
        Kernel(
            [Wait()],
            watch={"p": 0.2},
            on_peer_lost=lambda ctx, p: None,
            on_peer_back=lambda ctx, p: backs.append((ctx.now, p)),
        ),
        period=0.01,
        heartbeat_period=0.05,
    )
    system = System([watcher, peer()], cycle=0.01)
    system.start()
    system.run(0.2)
    system.kill("p")
    system.run(0.4)
    assert watcher.snapshot()["lost"] == ["p"]
    system._stopped.discard("p")  # thawed: ticking again in its old session
    system.run(0.3)
    assert backs == [] and watcher.snapshot()["lost"] == ["p"]
    system.kill("p")
    restarted_at = system.now
    system.restart(peer())
    system.run(0.3)
    assert [p for _, p in backs] == ["p"] and restarted_at <= backs[0][0] <= restarted_at + 0.06
    assert watcher.snapshot()["lost"] == []
