"""Sequence numbers per sender and session, time stamps against the receiver's clock, the sender
the transport vouches for: the attacks that once moved an arm, locked its ECP out and hid a freeze."""

from manipla.agents import Agent, Heartbeat, JointTarget, Role, State, System, encode
from manipla.agents.kernels import supervisor
from manipla.agents.messages import decode, new_session
from manipla.agents.sequence import SESSIONS_KEPT

from .test_core import Follow


def edp_alone() -> tuple[System, Agent]:
    from manipla.agents import Kernel

    edp = Agent("edp", Role.EDP, Kernel([Follow()], subscriptions=["edp/target"]))
    system = System([edp])
    system.start()
    return system, edp


def target(seq: int, session: int, sender: str = "ecp", stamp: float = 0.0, q: float = 0.01) -> bytes:
    return encode(sender, "edp/target", seq, stamp, JointTarget([q]), session)


def rejected(system: System) -> list[str]:
    return [e["reason"] for e in system.log.of_kind("rejected")]


def test_a_huge_sequence_number_from_a_forged_session_does_not_lock_out_the_genuine_sender():
    system, edp = edp_alone()
    genuine, forged = new_session(), new_session()
    assert edp.receive(target(5, genuine))
    assert edp.receive(target(2**62, forged, q=0.3))  # without TLS a forger gets this far ...
    assert edp.receive(target(6, genuine))  # ... but the genuine session goes on
    assert not edp.receive(target(6, genuine))  # a replay within a session is stale
    assert not edp.receive(target(2**62, forged))
    assert any("stale sequence number 6 from ecp" in r for r in rejected(system))


def test_a_restarted_sender_counts_from_one_again_and_is_accepted():
    _, edp = edp_alone()
    before, after = new_session(), new_session()
    assert edp.receive(target(2**62, before))  # its former self ended on a huge number
    assert edp.receive(target(1, after))  # restarted: a new session, from 1
    assert edp.receive(target(2, after))
    assert not edp.receive(target(2**62, before))  # the old session's numbers stay stale
    assert edp.snapshot()["received_seq"] == {"ecp edp/target": 2}  # from the session accepted last


def test_only_a_few_sessions_per_sender_are_remembered():
    _, edp = edp_alone()
    sessions = [new_session() for _ in range(SESSIONS_KEPT + 1)]
    for session in sessions:
        assert edp.receive(target(10, session))
    assert edp.receive(target(10, sessions[0]))  # the oldest was forgotten: it starts afresh
    assert not edp.receive(target(10, sessions[-1]))  # the newest is still remembered


def test_a_heartbeat_stamped_an_hour_ahead_is_rejected_and_the_frozen_peer_is_lost():
    mp = Agent("mp", Role.MP, supervisor(watch=["edp"], deadline=0.1))
    system = System([mp])
    system.start()
    system.run(0.05)
    assert mp.receive(encode("edp", "heartbeat/edp", 1, system.now, Heartbeat("active")))
    assert not mp.receive(encode("edp", "heartbeat/edp", 2, system.now + 3600.0, Heartbeat("active")))
    assert not mp.receive(encode("edp", "heartbeat/edp", 3, float("nan"), Heartbeat("active")))
    assert mp.receive(encode("edp", "heartbeat/edp", 4, system.now + 0.5, Heartbeat("active")))  # within 1 s
    system.run(0.7)  # no more heartbeats: edp froze
    faults = [e for e in system.log.of_kind("fault") if e.get("peer") == "edp"]
    assert faults and faults[0]["t"] <= 0.05 + 0.5 + 0.1 + 0.002  # seen at the latest stamp accepted + deadline
    assert any("stamped 3600.000 s ahead of this clock" in r for r in rejected(system))


def test_the_skew_allowed_comes_from_the_system_file(tmp_path):
    import yaml

    from manipla.agents.launcher import SystemFileError, build_system, load_system

    path = tmp_path / "system.yaml"
    spec = {"name": "mp", "role": "MP", "kernel": "manipla.agents.kernels:supervisor", "args": {"watch": []}}
    path.write_text(yaml.safe_dump({"agents": [spec], "max_clock_skew_s": 0.01}))
    mp = build_system(load_system(path)).agents["mp"]
    assert not mp.receive(encode("edp", "heartbeat/edp", 1, 0.05, Heartbeat("active")))  # 50 ms ahead: too far
    path.write_text(yaml.safe_dump({"agents": [spec], "max_clock_skew_s": "soon"}))
    try:
        load_system(path)
    except SystemFileError as exc:
        assert "max_clock_skew_s: must be a positive number of seconds" in str(exc)
    else:
        raise AssertionError("a max_clock_skew that is no number was accepted")


def test_an_envelope_under_another_senders_name_is_rejected():
    system, edp = edp_alone()
    assert not edp.receive(target(1, new_session(), sender="ecp"), "intruder")
    assert edp.receive(target(1, new_session(), sender="ecp"), "ecp")
    assert "envelope from ecp on edp/target came under intruder's name" in rejected(system)
    assert edp.state is State.ACTIVE


def test_an_in_process_envelope_has_no_session_and_keeps_its_old_bytes():
    data = encode("ecp", "edp/target", 1, 0.0, JointTarget([0.0]))
    assert b"session" not in data and decode(data)[0].session == 0
    assert decode(target(1, 7))[0].session == 7
