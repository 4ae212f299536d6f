"""The system file's zenoh section: checked with clear errors, turned into sessions."""

import json

import pytest
import yaml

from manipla.agents.launcher import SystemFileError, load_system
from manipla.agents.zenoh_settings import ZenohSettings

AGENT = {"name": "mp", "role": "MP", "kernel": "manipla.agents.kernels:supervisor", "args": {"watch": []}}


def system_file(tmp_path, zenoh):
    path = tmp_path / "system.yaml"
    path.write_text(yaml.safe_dump({"agents": [AGENT], "zenoh": zenoh}))
    return path


@pytest.mark.parametrize(
    "zenoh, message",
    [
        ({"mode": "router"}, "zenoh.mode: 'router' is not one of peer, client"),
        ({"connect": "tcp/10.0.0.5:7447"}, "zenoh.connect: expected a list of endpoints, got the string"),
        ({"connect": ["10.0.0.5:7447"]}, "zenoh.connect: '10.0.0.5:7447' is not an endpoint like tcp/HOST:PORT"),
        ({"listen": ["tcp/0.0.0.0:70000"]}, "zenoh.listen: port 70000 of 'tcp/0.0.0.0:70000' is not in 1..65535"),
        (
            {"mode": "client", "connect": ["tcp/r:7447"], "listen": ["tcp/0.0.0.0:7447"]},
            "zenoh.listen: a client does not listen",
        ),
        ({"mode": "client"}, "zenoh.connect: a client needs the endpoint of a router"),
        ({"routers": []}, r"zenoh: unknown field\(s\) \['routers'\]"),
        ({"prefix": "manipla/*"}, r"zenoh.prefix: 'manipla/\*' must be a non-empty key expression without wildcards"),
        (["peer"], "zenoh: expected a mapping"),
    ],
)
def test_bad_zenoh_settings_are_refused_with_a_clear_error(tmp_path, zenoh, message):
    with pytest.raises(SystemFileError, match=f"^{message}"):
        load_system(system_file(tmp_path, zenoh))


def test_good_settings_become_the_launcher_and_agent_sessions(tmp_path):
    data = load_system(
        system_file(tmp_path, {"mode": "peer", "listen": ["tcp/0.0.0.0:7447"], "connect": ["tcp/10.0.0.5:7447"]})
    )
    ports = iter(range(8001, 8100))
    sessions = ZenohSettings.parse(data["zenoh"]).sessions(lambda: next(ports), ["a", "b"])
    assert sessions.launcher.listen == ("tcp/0.0.0.0:7447",) and sessions.launcher.connect == ("tcp/10.0.0.5:7447",)
    a, b = sessions.groups["a"], sessions.groups["b"]
    assert a.listen == ("tcp/127.0.0.1:8001",) and b.listen == ("tcp/127.0.0.1:8002",)  # groups: loopback only
    assert a.connect == ("tcp/127.0.0.1:7447", "tcp/127.0.0.1:8002", "tcp/10.0.0.5:7447")  # a mesh
    assert b.connect == ("tcp/127.0.0.1:7447", "tcp/127.0.0.1:8001", "tcp/10.0.0.5:7447")
    assert sessions.operator.listen == () and set(sessions.operator.connect) >= {*a.listen, *b.listen}
    client = ZenohSettings.parse({"mode": "client", "connect": ["tcp/router.lan:7447"]})
    together = client.sessions(lambda: 1, ["a"])
    assert together.launcher == together.groups["a"] == together.operator == client  # everyone through the router
    assert together.listening() == []
    nothing_said = ZenohSettings().sessions(lambda: next(ports), ["a"])  # loopback on free ports
    assert nothing_said.listening() == ["tcp/127.0.0.1:8003", "tcp/127.0.0.1:8004"]
    assert nothing_said.groups["a"].connect == ("tcp/127.0.0.1:8003",)


def test_settings_reach_zenoh_config():
    from manipla.agents.zenoh_transport import settings_config

    config = settings_config(ZenohSettings.parse({"mode": "client", "connect": ["tcp/127.0.0.1:7447"]}))
    assert json.loads(config.get_json("mode")) == "client"
    assert json.loads(config.get_json("connect/endpoints")) == ["tcp/127.0.0.1:7447"]
    assert json.loads(config.get_json("listen/endpoints")) == []  # not Zenoh's default: every interface
    assert json.loads(config.get_json("scouting/multicast/enabled")) is False
    assert json.loads(config.get_json("scouting/gossip/enabled")) is False
