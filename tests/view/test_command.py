"""`manipla view`: what it refuses (`error: FILE: reason`, exit 2), and what it serves, where."""

import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from manipla.cli import main
from manipla.view import WHAT

from .conftest import FIXTURE_PLAN, PLAN


def refused(argv, capsys) -> str:
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert "Traceback" not in err and out == ""
    return err


@pytest.mark.parametrize(
    "content, reason",
    [
        (None, "no such file"),
        ('{"steps": []}', f"a JSON file that is none of {WHAT}"),
        ("just some words\n", f"not {WHAT}"),
        ('{"t": 0.5, "kind": "switch"}\n[1, 2]\n', f"not {WHAT}"),
        ('{"format": "manipla-rubik-plan", "version": 1}', "invalid at (top level): 'status' is a required property"),
        ('{"format": "manipla-rubik-plan", "version": 7}', "plan format version 7, this manipla reads 1"),
    ],
)
def test_a_file_it_cannot_show_is_refused_naming_the_file_and_why(tmp_path, capsys, content, reason):
    path = tmp_path / "input.json"
    if content is not None:
        path.write_text(content)
    assert refused(["view", str(path)], capsys) == f"error: {path}: {reason}\n"


def test_a_directory_and_a_binary_file_are_refused(tmp_path, capsys):
    assert refused(["view", str(tmp_path)], capsys) == f"error: {tmp_path}: not a file\n"
    binary = tmp_path / "picture.png"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff")
    assert refused(["view", str(binary)], capsys).startswith(f"error: {binary}: cannot be read as text")


def test_a_port_out_of_range_is_refused(capsys):
    assert (
        refused(["view", str(PLAN), "--port", "70000"], capsys)
        == "error: --port: 70000 is not a port number (0–65535)\n"
    )


@pytest.mark.wall_clock  # a server process against deadlines
def test_it_serves_the_page_on_loopback_says_where_and_stops_on_ctrl_c():
    """Started as a shell starts a background job — SIGINT ignored — Ctrl-C still stops it."""
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(
            [str(Path(__file__).resolve().parents[2] / "python"), os.environ.get("PYTHONPATH", "")]
        ),
    }
    process = subprocess.Popen(
        [sys.executable, "-m", "manipla.cli", "view", str(FIXTURE_PLAN), "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )
    try:
        line = process.stdout.readline()
        assert line.startswith(f"fixture view of {FIXTURE_PLAN}: http://127.0.0.1:"), line
        url = line.split(": ", 1)[1].split()[0]
        host, port = url.removeprefix("http://").split(":")
        spare = socket.create_connection((host, int(port)), timeout=5)  # as a browser's spare connection:
        time.sleep(0.3)  # opened, then closed unused
        spare.close()
        time.sleep(0.3)
        with urllib.request.urlopen(url, timeout=10) as response:
            assert response.status == 200 and b"<html" in response.read(2000)
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=20) == 0
        assert process.stderr.read() == "stopped\n"  # nothing else: no traceback for the spare connection
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


def test_a_fixture_plan_without_motion_is_refused(tmp_path, capsys):
    plan = json.loads(FIXTURE_PLAN.read_text())
    del plan["motion"]
    path = tmp_path / "heads.json"
    path.write_text(json.dumps(plan))
    assert (
        refused(["view", str(path)], capsys)
        == f"error: {path}: the plan has no motion of the agents to show; plan it with `manipla fixture plan`\n"
    )


def test_a_rubik_plan_that_failed_is_refused(tmp_path, capsys):
    plan = json.loads(PLAN.read_text())
    plan["status"] = "no_solution"
    path = tmp_path / "failed.json"
    path.write_text(json.dumps(plan))
    assert refused(["view", str(path)], capsys) == f"error: {path}: the plan's status is no_solution: nothing to show\n"


def test_a_trajectory_without_its_scene_is_refused(tmp_path, capsys):
    path = tmp_path / "old.json"
    path.write_text(json.dumps({"duration": 1.0, "t": [0.0, 1.0], "q": [[0.0], [0.0]], "joints": ["a"]}))
    assert refused(["view", str(path)], capsys) == (
        f"error: {path}: a closed-chain trajectory without its scene (written before trajectories carried it): "
        "write it again with `manipla chain plan SCENE --trajectory FILE`\n"
    )


def test_each_shipped_example_is_told_apart():
    from manipla.view import kind_of

    from .conftest import CHAIN_TRAJECTORY

    assert [kind_of(p) for p in (PLAN, FIXTURE_PLAN, CHAIN_TRAJECTORY)] == ["rubik", "fixture", "chain"]


def test_the_page_cannot_open_a_public_share_link(rubik_viewer):
    assert rubik_viewer.server.request_share_url() is None
    assert rubik_viewer.server._share_tunnel is None


def test_a_run_log_of_one_entry_is_a_run_log_not_a_json_file(tmp_path):
    from manipla.view import kind_of

    path = tmp_path / "one.jsonl"
    path.write_text('{"after": "reach", "agent": "ecp", "before": null, "kind": "switch", "t": 0.0}\n')
    assert kind_of(path) == "runlog"
