"""The demos' example files: found in $MANIPLA_EXAMPLES or the source checkout, or given by the user; a clear
error (never a traceback) when they are nowhere."""

import json

import pytest

from manipla import examples
from manipla.cli import main
from manipla.examples import ENV, ExampleNotFound, example

from tests.conftest import EXAMPLES

DEMO = "agents/dual_arm_push.yaml"


@pytest.fixture
def installed(monkeypatch):
    """As when manipla is installed without the repository: no checkout, no $MANIPLA_EXAMPLES."""
    monkeypatch.setattr(examples, "checkout_examples", lambda: None)
    monkeypatch.delenv(ENV, raising=False)


def test_an_example_is_found_in_the_checkout_wherever_the_process_runs(tmp_path, monkeypatch):
    monkeypatch.delenv(ENV, raising=False)
    monkeypatch.chdir(tmp_path)
    assert example(DEMO) == EXAMPLES / DEMO


def test_the_folder_in_the_environment_comes_first(tmp_path, monkeypatch):
    (tmp_path / "agents").mkdir()
    (tmp_path / DEMO).write_text((EXAMPLES / DEMO).read_text())
    monkeypatch.setenv(ENV, str(tmp_path))
    assert example(DEMO) == tmp_path / DEMO
    monkeypatch.setenv(ENV, str(tmp_path / "elsewhere"))  # not there: the checkout's
    assert example(DEMO) == EXAMPLES / DEMO


def test_the_users_file_is_taken_and_must_be_there(tmp_path):
    mine = tmp_path / "mine.yaml"
    mine.write_text("agents: []\n")
    assert example(DEMO, mine) == mine
    with pytest.raises(ExampleNotFound, match="nothing.yaml: no such file"):
        example(DEMO, tmp_path / "nothing.yaml")


def test_an_example_found_nowhere_says_how_to_give_it(installed):
    with pytest.raises(ExampleNotFound) as caught:
        example(DEMO, option="--system")
    message = str(caught.value)
    assert f"examples/{DEMO} not found" in message and "--system" in message and ENV in message
    assert isinstance(caught.value, FileNotFoundError) and isinstance(caught.value, ValueError)


def test_the_agents_demo_without_its_system_file_is_an_error_not_a_traceback(installed, capsys):
    assert main(["agents", "demo"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: example file examples/agents/dual_arm_push.yaml not found") and "--system" in err


def test_a_missing_file_given_to_a_demo_is_an_error_before_any_work(tmp_path, capsys):
    assert main(["agents", "demo", "--system", str(tmp_path / "no.yaml")]) == 2
    assert capsys.readouterr().err == f"error: {tmp_path / 'no.yaml'}: no such file\n"
    assert main(["demo", "--json", "--chain-scene", str(tmp_path / "no.yaml")]) == 2
    assert json.loads(capsys.readouterr().out)["error"]["message"] == f"{tmp_path / 'no.yaml'}: no such file"


def test_the_closed_chain_demo_is_skipped_without_its_scene(installed, tmp_path):
    from manipla.demo import closed_chain_demo

    skipped = closed_chain_demo(tmp_path)
    assert skipped["status"] == "skipped" and "examples/chain/beam_over_box.yaml not found" in skipped["reason"]
