"""Agents in separate processes over Zenoh on loopback: messages flow, deaths are seen."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from manipla.agents.launcher import free_port, load_system, process_argv, run_in_process, run_zenoh
from manipla.agents.zenoh_settings import ZenohSettings
from manipla.agents.zenoh_transport import ZenohTransport, session_config

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "agents" / "supervised_arm.yaml"  # MuJoCo EDP, ramping ECP, supervising MP


@pytest.fixture()
def system_file():
    return EXAMPLE


def entries(path: Path) -> list[dict]:
    """A run log's entries so far: a last line its process is still writing is left for later."""
    if not path.exists():
        return []
    text = path.read_text()
    return [json.loads(line) for line in text[: text.rfind("\n") + 1].splitlines()]


def test_in_process_run_of_the_same_system_reaches_the_goal(system_file, monkeypatch):
    monkeypatch.chdir(ROOT)
    system = run_in_process(load_system(system_file), duration=1.5)
    switches = [(e["agent"], e["after"]) for e in system.log.of_kind("switch")]
    assert ("ecp1", "hold") in switches
    assert not system.log.of_kind("fault")


@pytest.mark.parametrize("realtime", [False, True], ids=["normal", "realtime"])
def test_processes_exchange_messages_over_zenoh(system_file, tmp_path, monkeypatch, realtime):
    monkeypatch.chdir(ROOT)
    overrides = {"realtime_priority": True, "wake_latency_us": 0} if realtime else {}
    codes = run_zenoh(system_file, duration=4.0, log_dir=tmp_path / "logs", status=lambda _: None, overrides=overrides)
    assert codes == {"mp": 0, "ecp1": 0, "edp1": 0}
    ecp = entries(tmp_path / "logs" / "ecp1.jsonl")
    assert any(e["kind"] == "switch" and e["after"] == "hold" for e in ecp)  # saw the EDP reach the goal
    assert sum(e["kind"] == "message" and e["topic"] == "edp1/target" for e in ecp) > 50
    assert not [e for e in entries(tmp_path / "logs" / "mp.jsonl") if e["kind"] == "fault"]
    for name in codes:  # each process says how its loop ran
        (runner,) = [e for e in entries(tmp_path / "logs" / f"{name}.jsonl") if e["kind"] == "runner"]
        assert runner["agents"] == [name]
        if realtime:
            assert runner["scheduling"] == "SCHED_FIFO 50" or runner["scheduling"].startswith("normal (")
            assert runner["wake_latency"] == "held at 0 µs" or runner["wake_latency"].startswith("not held")
        else:
            assert (runner["scheduling"], runner["wake_latency"]) == ("normal", "default")


def test_an_mp_and_an_ecp_of_a_run_over_zenoh_replay_from_their_processes_logs(system_file, tmp_path, monkeypatch):
    """Each process records its agents' inputs with every tick: fed again, the MP and the ECP
    publish the same bytes at the same times; a changed input is noticed."""
    from manipla.agents.replay import replay
    from manipla.agents.runlog import read

    monkeypatch.chdir(ROOT)
    codes = run_zenoh(system_file, duration=3.0, log_dir=tmp_path / "logs", status=lambda _: None)
    assert codes == {"mp": 0, "ecp1": 0, "edp1": 0}
    for name in ("mp", "ecp1"):
        result = replay(read(tmp_path / "logs" / f"{name}.jsonl"), name)
        assert result.identical, result.mismatch
        assert result.compared > (100 if name == "ecp1" else 20)  # targets at 500 Hz; heartbeats at 20 Hz
    with pytest.raises(ValueError, match="reads the simulated world"):
        replay(read(tmp_path / "logs" / "edp1.jsonl"), "edp1")
    log = read(tmp_path / "logs" / "ecp1.jsonl")
    tick = next(e for e in log.entries if e["kind"] == "tick" and any(i[0] == "message" for i in e.get("inputs", ())))
    tick["inputs"] = [i for i in tick["inputs"] if i[0] != "message"]  # a state the ECP never got
    for later in (e for e in log.entries if e["kind"] == "tick" and e["t"] > tick["t"]):
        later.pop("inputs", None)
    assert not replay(log, "ecp1").identical


@pytest.mark.parametrize("mode", ["peer", "client"])
def test_killing_the_edp_process_is_detected_and_the_mp_goes_safe(system_file, tmp_path, monkeypatch, mode):
    monkeypatch.chdir(ROOT)
    logs = {n: tmp_path / f"{n}.jsonl" for n in ("mp", "ecp1", "edp1")}
    # peer: a mesh of loopback peers, as the launcher makes; client: every agent a client of a router,
    # as across hosts
    router = f"tcp/127.0.0.1:{free_port()}"
    settings = ZenohSettings() if mode == "peer" else ZenohSettings("client", (), (router,))
    sessions = settings.sessions(free_port, list(logs))
    hub = ZenohTransport(
        session_config(listen=sessions.launcher.listen or [router], mode="peer" if mode == "peer" else "router")
    )
    procs = {n: subprocess.Popen(process_argv(system_file, n, sessions.groups[n], 8, logs[n])) for n in logs}
    try:
        started = time.time()
        while not any(e["kind"] == "message" for e in entries(logs["edp1"])):  # the EDP is running
            assert time.time() - started < 30, "the EDP process did not start"
            time.sleep(0.1)
        time.sleep(0.5)
        killed_at = time.time()
        procs["edp1"].send_signal(signal.SIGKILL)  # no goodbye: the process just dies
        for n in ("mp", "ecp1"):
            assert procs[n].wait(timeout=30) == 0
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
        hub.close()
    mp = entries(logs["mp"])
    faults = [e for e in mp if e["kind"] == "fault" and e.get("peer") == "edp1"]
    assert faults, "the MP never noticed the EDP's death"
    assert 0 <= faults[0]["t"] - killed_at < 0.5  # the target: a dead agent seen within 500 ms
    assert any(e["kind"] == "switch" and e["after"] == "safe" for e in mp)
    assert any(e["kind"] == "message" and e["topic"] == "ecp/command" for e in mp)


def test_agents_run_command(capsys, tmp_path, monkeypatch):
    from manipla.cli import main

    monkeypatch.chdir(ROOT)
    code = main(["agents", "run", str(EXAMPLE), "--duration", "1.5", "--log-dir", str(tmp_path), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["faults"] == [] and set(summary["agents"]) == {"mp", "ecp1", "edp1"}
    assert (tmp_path / "run.jsonl").stat().st_size > 0
    assert main(["agents", "run", str(tmp_path / "missing.yaml")]) == 2
    assert "not found" in capsys.readouterr().err


@pytest.mark.parametrize(
    "flags, says",
    [
        (["--realtime"], "apply to --transport zenoh only"),
        (["--wake-latency-us", "0"], "apply to --transport zenoh only"),
        (["--transport", "zenoh", "--wake-latency-us", "-3"], "--wake-latency-us: wake latency must be"),
        (["--transport", "zenoh", "--wake-latency-us", "3000000000"], "from 0 to 2147483647"),
    ],
)
def test_real_time_flags_are_checked_before_anything_runs(capsys, tmp_path, monkeypatch, flags, says):
    from manipla.cli import main

    monkeypatch.chdir(ROOT)
    assert main(["agents", "run", str(EXAMPLE), "--log-dir", str(tmp_path / "logs"), *flags]) == 2
    assert says in capsys.readouterr().err
    assert not (tmp_path / "logs").exists()


def test_dual_arm_demo_reaches_together_then_pushes_with_force_feedback(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    system = run_in_process(load_system(ROOT / "examples" / "agents" / "dual_arm_push.yaml"), duration=3.0)
    switch_at = {(e["agent"], e["after"]): e["t"] for e in system.log.of_kind("switch")}
    assert ("mp", "finished") in switch_at, "the MP did not finish the task"
    # Synchronised: the MP orders the push only after both arms reported reaching.
    assert switch_at[("ecp1", "report_reach")] <= switch_at[("mp", "push")]
    assert switch_at[("ecp2", "report_reach")] <= switch_at[("mp", "push")]
    ecp2 = system.agents["ecp2"]
    assert abs(ecp2.ctx.latest("force2/wrench").force[2] - 20.0) < 1.0  # the wrist sensor, through the VSP
    assert not system.log.of_kind("fault")


def test_a_process_that_cannot_start_fails_the_run_and_an_old_log_is_not_read(capsys, tmp_path, monkeypatch):
    from manipla.cli import main

    monkeypatch.chdir(ROOT)
    bad = tmp_path / "bad.yaml"
    bad.write_text(EXAMPLE.read_text().replace("robot: irp6_5dof", "robot: no_such_robot"))
    logs = tmp_path / "logs"
    logs.mkdir()
    (logs / "edp1.jsonl").write_text('{"t": 1.0, "kind": "fault", "agent": "edp1", "reason": "an old run"}\n')
    code = main(
        ["agents", "run", str(bad), "--transport", "zenoh", "--duration", "1.5", "--log-dir", str(logs), "--json"]
    )
    summary = json.loads(capsys.readouterr().out)
    assert code == 1
    assert summary["exit_codes"]["edp1"] == 2 and summary["exit_codes"]["mp"] == 0
    assert "process edp1 exited with code 2" in summary["problems"]
    assert not [f for f in summary["faults"] if f["reason"] == "an old run"]


def test_the_launcher_ignores_what_is_not_a_heartbeat_on_a_heartbeat_topic_or_not_the_senders():
    from manipla.agents import Heartbeat, JointState, encode
    from manipla.agents.launcher import _note_heartbeat

    states: dict[str, str] = {}
    _note_heartbeat(b"not msgpack", states, "evil")
    _note_heartbeat(encode("evil", "heartbeat/evil", 1, 0.0, JointState([0.0], [0.0])), states, "evil")
    _note_heartbeat(encode("edp1", "heartbeat/edp1", 1, 0.0, Heartbeat("finalized")), states, "evil")  # not evil's
    assert states == {}
    _note_heartbeat(encode("edp1", "heartbeat/edp1", 1, 0.0, Heartbeat("active")), states, "edp1")
    assert states == {"edp1": "active"}


@pytest.mark.parametrize(
    "group, flags, says",
    [
        ("nobody", [], "process nobody: no process group or agent 'nobody'"),
        ("ecp1", ["--wake-latency-us", "-1"], "process ecp1: wake latency must be a whole number"),
        ("ecp1", ["--log", "/proc/no/such/dir/log.jsonl"], "process ecp1: "),
    ],
)
def test_a_process_that_cannot_start_says_why_and_exits(group, flags, says):
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "manipla.agents.process",
            str(EXAMPLE),
            group,
            "--connect",
            f"tcp/127.0.0.1:{free_port()}",
            *flags,
        ],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
    )
    assert done.returncode == 2
    assert says in done.stderr and "Traceback" not in done.stderr


@pytest.mark.parametrize("how", ["ctrl-c", "sigterm"])
def test_ctrl_c_or_sigterm_stops_every_process_in_order(tmp_path, how):
    import os

    launcher = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "manipla.cli",
            "agents",
            "run",
            str(EXAMPLE),
            "--transport",
            "zenoh",
            "--duration",
            "60",
            "--log-dir",
            str(tmp_path),
            "--json",
        ],
        stdout=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        start_new_session=True,
    )
    try:
        # Every process has taken its stop signals over: it does so just before its agents activate,
        # and one still starting (importing MuJoCo, say) dies of a SIGTERM or a Ctrl-C. A message in
        # the EDP's log says only that the EDP runs: it logs what it publishes too.
        started = time.time()
        while not all(
            any(e["kind"] == "lifecycle" and e["transition"] == "activate" for e in entries(tmp_path / f"{name}.jsonl"))
            for name in ("mp", "ecp1", "edp1")
        ):
            assert time.time() - started < 30, "the processes did not all start"
            assert launcher.poll() is None, "the launcher ended before its processes started"
            time.sleep(0.1)
        if how == "ctrl-c":
            os.killpg(launcher.pid, signal.SIGINT)  # a terminal's Ctrl-C reaches the whole group
        else:
            launcher.send_signal(signal.SIGTERM)  # only the launcher
        out, _ = launcher.communicate(timeout=30)
    finally:
        if launcher.poll() is None:
            os.killpg(launcher.pid, signal.SIGKILL)
    summary = json.loads(out)
    assert summary["exit_codes"] == {"mp": 0, "ecp1": 0, "edp1": 0} and summary["problems"] == []
    for name in ("mp", "ecp1", "edp1"):  # each left through the lifecycle, not by being killed
        assert any(
            e["kind"] == "lifecycle" and e["transition"] == "shutdown" for e in entries(tmp_path / f"{name}.jsonl")
        )
    assert not summary["faults"]  # a peer that says goodbye has departed, not failed


def test_the_dual_arm_demo_runs_over_zenoh_too(capsys, tmp_path, monkeypatch):
    from manipla.cli import main

    monkeypatch.chdir(ROOT)
    code = main(["agents", "demo", "--transport", "zenoh", "--duration", "8", "--log-dir", str(tmp_path), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and set(summary["exit_codes"].values()) == {0} and not summary["faults"]
    notes = [e["text"] for e in entries(tmp_path / "ui.jsonl") if e["kind"] == "note"]
    assert any("ecp1 reports reach done" in n for n in notes) and any("ecp2 reports reach done" in n for n in notes)
    assert any("ecp2 reports push done" in n for n in notes)  # the force held with the VSP's feedback
    assert any("mp reports task done" in n for n in notes)


def test_two_hosts_shares_of_one_system_run_it_together_through_a_router(tmp_path, monkeypatch):
    """`agents run --groups`: here the MP and the ECP, in a second launcher the EDP, all clients of
    one router (on loopback; on two hosts only the router's address changes)."""
    monkeypatch.chdir(ROOT)
    router = f"tcp/127.0.0.1:{free_port()}"
    data = load_system(EXAMPLE)
    data["zenoh"] = {"mode": "client", "connect": [router]}
    for spec in data["agents"]:
        spec["startup_s"] = 30.0  # the hosts' shares start one after the other
    system = tmp_path / "two_hosts.yaml"
    system.write_text(yaml.safe_dump(data))
    hub = ZenohTransport(session_config(listen=[router], mode="router"))
    other = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "manipla.cli",
            "agents",
            "run",
            str(system),
            "--transport",
            "zenoh",
            "--groups",
            "edp1",
            "--duration",
            "60",
            "--log-dir",
            str(tmp_path / "b"),
            "--json",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        started = time.time()  # the arms' host first
        while not any(e["kind"] == "message" for e in entries(tmp_path / "b" / "edp1.jsonl")):
            assert time.time() - started < 40, "the EDP's launcher did not start"
            time.sleep(0.1)
        codes = run_zenoh(system, duration=4.0, log_dir=tmp_path / "a", status=lambda _: None, only=["mp", "ecp1"])
        other.send_signal(signal.SIGTERM)  # its share stops in order too
        out, _ = other.communicate(timeout=30)
    finally:
        if other.poll() is None:
            other.kill()
        hub.close()
    assert codes == {"mp": 0, "ecp1": 0} and json.loads(out)["exit_codes"] == {"edp1": 0}
    assert not (tmp_path / "a" / "edp1.jsonl").exists()  # the EDP ran in the other launcher
    ecp = entries(tmp_path / "a" / "ecp1.jsonl")
    assert any(e["kind"] == "switch" and e["after"] == "hold" for e in ecp)  # it saw the far EDP arrive
    assert not [e for e in entries(tmp_path / "a" / "mp.jsonl") if e["kind"] == "fault"]


@pytest.mark.parametrize(
    "groups, says", [("edp9", "no process group 'edp9'"), ("edp1", "clients of a router"), (",", "name at least one")]
)
def test_a_share_that_cannot_run_is_refused_with_the_reason(groups, says, capsys, tmp_path):
    from manipla.cli import main

    code = main(["agents", "run", str(EXAMPLE), "--transport", "zenoh", "--groups", groups, "--log-dir", str(tmp_path)])
    assert code == 2 and says in capsys.readouterr().err
