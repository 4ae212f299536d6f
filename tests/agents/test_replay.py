"""Run logs read back: the timeline, a crash-truncated log, deterministic replay of one agent."""

import base64
import json

import pytest

from manipla.agents import Wrench, decode, encode
from manipla.agents.launcher import run_in_process
from manipla.agents.replay import replay, timeline
from manipla.agents.runlog import read

from .demo import demo


@pytest.fixture(scope="module")
def run_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("log") / "run.jsonl"
    run_in_process(demo(), duration=3.0, log_path=path)
    return path


def cut(path, tmp_path, keep: float):
    """The log as a crash would leave it: cut at a fraction of its bytes, mid-line."""
    text = path.read_bytes()
    short = tmp_path / "cut.jsonl"
    end = int(len(text) * keep)
    while text[end - 1 : end] in (b"\n", b"}"):  # make sure the last line is broken
        end -= 1
    short.write_bytes(text[:end])
    return short


def test_a_truncated_log_is_read_and_the_cut_is_reported(run_log, tmp_path):
    whole = read(run_log)
    assert not whole.problems and not whole.truncated
    short = read(cut(run_log, tmp_path, 0.6))
    assert short.truncated and len(short.problems) == 1 and "truncated" in short.problems[0]
    assert 0 < len(short.entries) < len(whole.entries)
    assert short.entries == whole.entries[: len(short.entries)]  # everything before the cut survives
    lines = timeline(short)
    assert any("ecp1: behaviour wait_reach → reach" in line for line in lines)
    assert lines[-1].startswith("problem: cut.jsonl line") and "truncated" in lines[-1]


def test_replaying_an_agent_gives_the_logged_outputs_even_from_a_cut_log(run_log, tmp_path):
    for name in ("mp", "ecp2", "ui"):
        result = replay(read(run_log), name)
        assert result.identical and result.compared > 20, (name, result)
    cut_result = replay(read(cut(run_log, tmp_path, 0.6)), "ecp2")
    assert cut_result.identical and 0 < cut_result.compared < replay(read(run_log), "ecp2").compared


def test_replay_notices_when_the_inputs_differ(run_log, tmp_path):
    """Zero one force reading while the ECP waits for the push to hold: the replayed ECP then
    starts its hold time again and reports later than the log says."""
    lines = run_log.read_text().splitlines()
    for i, line in enumerate(lines):
        entry = json.loads(line)
        if entry["kind"] == "message" and entry["topic"] == "force2/wrench" and entry["t"] > 1.2:
            envelope, _ = decode(base64.b64decode(entry["data"]))
            forged = encode(
                envelope.sender, envelope.topic, envelope.seq, envelope.stamp, Wrench([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
            )
            entry["data"] = base64.b64encode(forged).decode()
            lines[i] = json.dumps(entry, sort_keys=True)
            break
    forged_log = tmp_path / "forged.jsonl"
    forged_log.write_text("\n".join(lines) + "\n")
    result = replay(read(forged_log), "ecp2")
    assert not result.identical and result.mismatch


def test_world_readers_are_not_replayed(run_log):
    with pytest.raises(ValueError, match="reads the simulated world"):
        replay(read(run_log), "edp2")


def test_a_wall_clock_log_is_refused_at_once(run_log, tmp_path, capsys):
    from manipla.cli import main

    zenoh_log = tmp_path / "zenoh.jsonl"  # what a Zenoh process writes first: its wall-clock loop
    zenoh_log.write_text(
        json.dumps({"t": 1.8e9, "kind": "runner", "agents": ["mp"], "scheduling": "normal", "wake_latency": "default"})
        + "\n"
        + run_log.read_text()
    )
    with pytest.raises(ValueError, match="wall clock"):
        replay(read(zenoh_log), "mp")
    assert main(["agents", "replay", str(zenoh_log), "--check", "mp"]) == 2
    assert "error:" in capsys.readouterr().err


def test_the_replay_command(run_log, tmp_path, capsys):
    from manipla.cli import main

    assert main(["agents", "replay", str(cut(run_log, tmp_path, 0.5)), "--check", "mp"]) == 0
    out = capsys.readouterr().out
    assert "replay of mp:" in out and "identical to the log" in out and "truncated" in out
