"""Zenoh on mutual TLS with the system's access control, on loopback: who gets through.

The receiver is an EDP ("edp1") taking joint targets and watching its ECP's
heartbeat; the genuine ECP holds ecp1's certificate, the intruder the MP's
(an authenticated group, on another host, gone rogue), and two more
sessions hold no certificate or one of another CA. Run once with the
receiver a peer the others connect to (as in the launcher's mesh, each
peer checks what it receives) and once with everyone a client of a router
(across hosts: the router checks what each client sends).
"""

import itertools
import json
import time
from pathlib import Path

import pytest
import zenoh

from manipla.agents import Agent, Heartbeat, JointTarget, Kernel, Role, encode
from manipla.agents.access import access_control
from manipla.agents.certs import make
from manipla.agents.launcher import free_port
from manipla.agents.messages import Command, decode, new_session
from manipla.agents.runlog import RunLog
from manipla.agents.zenoh_tls import TlsSettings
from manipla.agents.zenoh_transport import ZenohTransport, session_config

from .test_core import Follow

ROOT = Path(__file__).resolve().parents[2]
GROUPS = {"mp": ["mp"], "ecp1": ["ecp1"], "edp1": ["edp1"]}
ACCESS = access_control(GROUPS, "manipla")


@pytest.fixture(scope="module")
def certs(tmp_path_factory) -> tuple[TlsSettings, TlsSettings]:
    """This system's certificates, and those of another CA (with an `ecp1` of its own)."""
    base = tmp_path_factory.mktemp("tls")
    make(base / "ours", ["mp", "ecp1", "edp1", "router", "operator"], 1)
    make(base / "theirs", ["ecp1"], 1)
    return tuple(
        TlsSettings(base / d / "ca.pem", str(base / d / "{group}.pem"), str(base / d / "{group}.key"))
        for d in ("ours", "theirs")
    )


def session(tls, identity: str, mode: str, listen=(), connect=()) -> ZenohTransport:
    return ZenohTransport(session_config(listen, connect, mode, tls, identity, None if tls is None else ACCESS))


def edp(transport) -> tuple[Agent, list[tuple[str, object]]]:
    """An EDP on `transport`, and (origin, message) for each message its transport handed it."""
    agent = Agent(
        "edp1", Role.EDP, Kernel([Follow()], subscriptions={"edp1/target": JointTarget}, watch={"ecp1": 10.0})
    )
    handed: list[tuple[str, object]] = []
    receive = agent.receive
    agent.receive = lambda data, origin=None: (handed.append((origin, decode(data)[1])), receive(data, origin))[1]
    agent.attach(transport, RunLog(), clock=time.time)
    transport.serve(agent)
    return agent, handed


def target(sender: str, seq: int, q: float, session: int) -> bytes:
    return encode(sender, "edp1/target", seq, time.time(), JointTarget([q]), session)


def until(condition, seconds: float = 5.0) -> bool:
    """Whether condition() came true within `seconds` (it is called until then, side effects and all)."""
    deadline = time.time() + seconds
    while time.time() < deadline:
        if condition():
            return True
        time.sleep(0.02)
    return False


def alive(transport) -> set[str]:
    """The liveliness tokens `transport` sees."""
    return {
        str(r.ok.key_expr)
        for r in transport.session.liveliness().get("manipla/alive/*", timeout=1.0)
        if r.ok is not None
    }


@pytest.mark.parametrize("layout", ["peer", "router"])
def test_only_the_genuine_group_gets_through(certs, layout):
    ours, theirs = certs
    endpoint = f"tls/127.0.0.1:{free_port()}"
    mode = "peer" if layout == "peer" else "client"
    opened = []
    if layout == "router":
        opened.append(session(ours, "router", "router", listen=[endpoint]))
        receiver = session(ours, "edp1", mode, connect=[endpoint])
    else:
        receiver = session(ours, "edp1", mode, listen=[endpoint])
    opened.append(receiver)
    agent, handed = edp(receiver)
    try:
        genuine, intruder, operator = (
            session(ours, name, mode, connect=[endpoint]) for name in ("ecp1", "mp", "operator")
        )
        opened += [genuine, intruder, operator]
        strangers = []
        for tls in (None, theirs):  # no certificate; one the CA never signed
            if layout == "router":  # a client that reaches no router is not even opened
                with pytest.raises(zenoh.ZError):
                    session(tls, "ecp1", mode, connect=[endpoint])
            else:
                strangers.append(session(tls, "ecp1", mode, connect=[endpoint]))
        opened += strangers
        assert all(not s.session.info.links() for s in strangers)  # the handshake refused them
        forged, numbers = new_session(), itertools.count(1)
        assert until(
            lambda: (
                (genuine.publish("edp1/target", target("ecp1", next(numbers), 0.1, 7), "ecp1"), receiver.deliver())[1]
                > 0
            )
        )  # the link is up
        for rogue in (intruder, *strangers):
            rogue.publish("edp1/target", target("ecp1", 2**62, 0.9, forged), "ecp1")  # under ecp1's name
            rogue.publish(
                "heartbeat/ecp1",
                encode("ecp1", "heartbeat/ecp1", 2**62, time.time(), Heartbeat("finalized"), forged),
                "ecp1",
            )  # a false goodbye
        intruder.publish("edp1/target", target("ecp1", 2**62, 0.8, forged), "mp")  # its own key, ecp1's envelope
        intruder.announce("mp")
        intruder.announce("ecp2")  # a liveliness token under a name not its own
        time.sleep(0.3)
        genuine.publish("edp1/target", target("ecp1", next(numbers), 0.2, 7), "ecp1")
        assert until(lambda: (receiver.deliver(), agent.ctx.latest("edp1/target").q == [0.2])[1])
        assert until(lambda: (receiver.deliver(), ("mp", JointTarget([0.8])) in handed)[1])  # sent before
        forgeries = [(o, m) for o, m in handed if isinstance(m, Heartbeat) or m.q != [0.1] and m.q != [0.2]]
        assert forgeries == [("mp", JointTarget([0.8]))]  # only what the intruder put under its own name
        assert {o for o, _ in handed} == {"ecp1", "mp"} and not agent.log.of_kind("departed")
        seen: set[str] = set()
        assert until(lambda: "manipla/alive/mp" in (seen.update(alive(receiver)) or seen))
        assert seen == {"manipla/alive/mp"}  # its own token; none under a name not its own
        assert [e["reason"] for e in agent.log.of_kind("rejected")] == [
            "envelope from ecp1 on edp1/target came under mp's name"
        ]
        linked = {link.auth_identifier for link in receiver.session.info.links()}  # who the receiver talks to
        assert linked == ({"ecp1", "mp", "operator"} if layout == "peer" else {"router"})
        replies: dict[str, list[str]] = {"mp": [], "operator": []}
        for name, asker in (("mp", intruder), ("operator", operator)):  # only the operator may ask an agent
            stop = encode("operator", "edp1/request", 1, time.time(), Command("stop"), new_session())
            asker.session.get(
                "manipla/agent/edp1/request",
                lambda r, name=name: replies[name].append(
                    r.ok.payload.to_bytes().decode() if r.ok is not None else "error"
                ),
                payload=stop,
                timeout=1.0,
            )
        assert until(lambda: (receiver.deliver(), replies["operator"])[1])
        assert replies["operator"][0].startswith("rejected") and replies["mp"] == []  # edp1 takes no requests
    finally:
        for s in reversed(opened):
            s.close()


def test_a_system_on_tls_runs_under_the_launcher_and_answers_the_operator(tmp_path, monkeypatch):
    """The supervised arm in three processes, a mesh of TLS peers each enforcing the access control;
    the operator's status query, over TLS as `operator`, reaches every agent."""
    import threading

    import yaml

    from manipla.agents.launcher import run_zenoh
    from manipla.agents.status import load_settings, query_states

    monkeypatch.chdir(ROOT)
    make(tmp_path / "certs", ["mp", "ecp1", "edp1", "operator"], 1)
    data = yaml.safe_load((ROOT / "examples" / "agents" / "supervised_arm.yaml").read_text())
    data["zenoh"] = {"tls": {"ca": "certs/ca.pem", "certificate": "certs/{group}.pem", "key": "certs/{group}.key"}}
    system = tmp_path / "tls.yaml"
    system.write_text(yaml.safe_dump(data))
    listening, states = [], {}

    def answered() -> bool:  # every agent, and the EDP has had the ECP's orders
        states.update(query_states(load_settings(tmp_path / "logs"), timeout=2.0, expect=("mp", "ecp1", "edp1")))
        return len(states) == 3 and states["edp1"]["received_seq"].get("ecp1 edp1/target", 0) > 0

    def ask() -> None:
        until(lambda: (tmp_path / "logs" / "zenoh.json").exists(), 20)
        until(answered, 12)

    asker = threading.Thread(target=ask)
    asker.start()
    codes = run_zenoh(
        system, duration=5.0, log_dir=tmp_path / "logs", status=lambda _: None, on_listen=listening.extend
    )
    asker.join()
    assert codes == {"mp": 0, "ecp1": 0, "edp1": 0}
    assert listening and all(e.startswith("tls/127.0.0.1:") for e in listening)
    logs = {n: [json.loads(x) for x in (tmp_path / "logs" / f"{n}.jsonl").read_text().splitlines()] for n in codes}
    assert any(e["kind"] == "switch" and e["after"] == "hold" for e in logs["ecp1"])  # the EDP's states arrived
    assert not any(e["kind"] in ("fault", "rejected") for n in codes for e in logs[n])
    assert set(states) == {"mp", "ecp1", "edp1"} and states["edp1"]["received_seq"].get("ecp1 edp1/target", 0) > 0
    assert len({s["session"] for s in states.values()}) == 3 and 0 not in {s["session"] for s in states.values()}


def test_the_router_command_gives_the_systems_configuration_and_it_opens(tmp_path, capsys):
    import yaml

    from manipla.cli import main

    make(tmp_path / "certs", ["mp", "router"], 1)
    spec = {"name": "mp", "role": "MP", "kernel": "manipla.agents.kernels:supervisor", "args": {"watch": []}}
    tls = {"ca": "certs/ca.pem", "certificate": "certs/{group}.pem", "key": "certs/{group}.key"}
    system = tmp_path / "system.yaml"
    system.write_text(
        yaml.safe_dump({"agents": [spec], "zenoh": {"mode": "client", "connect": ["tls/r:7447"], "tls": tls}})
    )
    endpoint = f"tls/127.0.0.1:{free_port()}"
    assert main(["agents", "router", str(system), "--listen", endpoint, "--print-config"]) == 0
    config = json.loads(capsys.readouterr().out)
    assert config["mode"] == "router" and config["listen"]["endpoints"] == [endpoint]
    assert config["transport"]["link"]["tls"]["enable_mtls"] is True
    assert config["transport"]["link"]["tls"]["listen_certificate"] == str(tmp_path / "certs" / "router.pem")
    assert {"id": "group-mp", "cert_common_names": ["mp"]} in config["access_control"]["subjects"]
    router = zenoh.open(zenoh.Config.from_json5(json.dumps(config)))
    try:
        client = session(
            TlsSettings(
                tmp_path / "certs" / "ca.pem",
                str(tmp_path / "certs" / "{group}.pem"),
                str(tmp_path / "certs" / "{group}.key"),
            ),
            "mp",
            "client",
            connect=[endpoint],
        )
        assert [link.auth_identifier for link in client.session.info.links()] == ["router"]
        client.close()
    finally:
        router.close()
    assert main(["agents", "router", str(system), "--listen", "tcp/0.0.0.0:7447", "--print-config"]) == 2
    assert "error: --listen: 'tcp/0.0.0.0:7447' is not a tls/HOST:PORT endpoint" in capsys.readouterr().err
