"""The UI agent starts the task, shows progress, stops it; snapshots in-process."""

from manipla.agents import Command, State, encode
from manipla.agents.launcher import build_system, run_in_process

from .demo import demo


def notes(system) -> list[str]:
    return [e["text"] for e in system.log.of_kind("note") if e["agent"] == "ui"]


def test_without_the_ui_nothing_starts():
    data = demo(drop=("camera", "ui"))
    system = run_in_process(data, duration=0.5)
    assert system.agents["mp"].behaviour == "wait_start"
    assert not [e for e in system.log.of_kind("message") if e["topic"].endswith("/target")]  # no arm moved


def test_the_ui_starts_the_task_shows_progress_and_ends_the_run_with_it():
    system = run_in_process(demo(), duration=5.0)
    start = [e for e in system.log.of_kind("message") if e["topic"] == "mp/command"]
    assert start and start[0]["sender"] == "ui"
    lines = notes(system)
    assert any("mp: active, reach" in line for line in lines)
    assert any("ecp2 reports push done" in line for line in lines)
    assert lines[-1].endswith("mp reports task done")
    assert system.now < 2.0  # ended when the UI saw the task done, not at the 5 s duration


def test_the_ui_stops_the_task_after_its_time():
    system = run_in_process(demo(ui={"stop_after": 0.3}), duration=5.0)
    mp = system.agents["mp"]
    assert mp.behaviour == "safe"
    report = mp.ctx.latest("report/mp")
    assert report.status == "interrupted" and report.name == "reach" and "stop requested by ui" in report.detail
    assert system.agents["ecp1"].ctx.latest("ecp/command").name == "hold"
    assert any("mp reports reach interrupted" in line for line in notes(system))
    for ecp in ("ecp1", "ecp2"):  # held on the way, an ECP never says "reach done"
        own = mp.ctx.latest(f"report/{ecp}")
        assert own.name == "reach" and own.status == "interrupted" and "rad from the goal" in own.detail
    assert system.agents["ui"].current is None and system.now < 1.0


def test_a_stop_request_to_the_ui_stops_the_task():
    """The request a Zenoh query carries, handed over directly (the in-process equivalent)."""
    system = build_system(demo())
    system.start()
    system.run(0.2)
    ui = system.agents["ui"]
    assert ui.receive(encode("operator", "ui/request", 1, system.now, Command("stop")))
    system.run(1.0)
    assert system.agents["mp"].behaviour == "safe" and ui.current is None


def test_the_state_snapshot_in_process():
    system = build_system(demo())
    system.start()
    system.run(0.3)
    snapshot = system.snapshot()
    assert set(snapshot) == {"ui", "mp", "ecp1", "ecp2", "edp1", "edp2", "force2"}
    edp = snapshot["edp2"]
    assert edp["state"] == State.ACTIVE.value and edp["behaviour"] == "servo" and edp["role"] == "EDP"
    assert edp["sent_seq"] == system.agents["edp2"]._seq > 100
    assert edp["received_seq"]["ecp2 edp2/target"] > 0
    assert snapshot["mp"]["behaviour"] == "reach"


def test_a_run_whose_task_did_not_finish_fails_and_says_so(capsys, tmp_path, monkeypatch):
    from manipla.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["agents", "demo", "--duration", "1", "--log-dir", str(tmp_path / "short")]) == 1  # reach only
    assert "the task did not finish: the UI never saw the MP report it done" in capsys.readouterr().out
    assert main(["agents", "demo", "--log-dir", str(tmp_path / "whole")]) == 0  # ends with the task
    assert "mp reports task done" in capsys.readouterr().out
