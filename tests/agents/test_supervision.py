"""Supervision both ways in the shipped systems (with the watch arguments added): whoever loses its
supervisor goes safe by itself."""

from pathlib import Path

import numpy as np
import pytest

from manipla.agents.launcher import build_system, load_system

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "agents"


def _supervised(name: str, watch: dict) -> dict:
    """A shipped system with supervision both ways: `watch` maps an agent to the arguments that
    make it watch its supervisor."""
    data = load_system(EXAMPLES / name)
    for spec in data["agents"]:
        spec.setdefault("args", {}).update(watch.get(spec["name"], {}))
    return data


def _joints(system, edp: str) -> np.ndarray:
    return system.agents[edp].kernel.behaviours[0].driver.joints()[0]


@pytest.mark.parametrize("killed, watcher, safe", [("mp", "ecp1", "orphaned"), ("ecp1", "edp1", "stopped")])
def test_an_arm_whose_mp_or_ecp_dies_mid_motion_holds_where_it_stands(killed, watcher, safe):
    system = build_system(_supervised("supervised_arm.yaml", {"ecp1": {"mp": "mp"}, "edp1": {"ecp": "ecp1"}}))
    system.start()
    system.run(0.5)
    moving = _joints(system, "edp1")
    system.kill(killed)
    system.run(0.3)  # the deadline is 0.2 s
    assert system.agents[watcher].current.name == safe
    held = _joints(system, "edp1")
    assert np.abs(held - moving).max() > 1e-3  # it was moving when its supervisor died
    system.run(1.0)
    assert np.abs(_joints(system, "edp1") - held).max() < 2e-3  # and now it holds
    notes = [e["text"] for e in system.log.of_kind("note")]
    assert any(f"lost {killed}" in n and "holding where the arm stands" in n for n in notes)
    system.stop()


def test_the_ui_that_loses_the_mp_says_so_and_the_run_ends():
    system = build_system(
        _supervised("dual_arm_push.yaml", {"ui": {"deadline": 0.5}, "ecp1": {"mp": "mp"}, "ecp2": {"mp": "mp"}})
    )
    system.start()
    system.run(0.5)
    system.kill("mp")
    system.run(1.0)
    ui = system.agents["ui"]
    assert ui.current is None  # its work is over
    notes = [e["text"] for e in system.log.of_kind("note")]
    assert any("ui: lost the MP (mp)" in n for n in notes)
    assert {system.agents[e].current.name for e in ("ecp1", "ecp2")} == {"orphaned"}
    system.stop()


def _watcher(deadline: float = 0.2):
    """An ECP that watches its MP, its MP's first heartbeat taken at time 0."""
    from manipla.agents import Agent, Heartbeat, Role, encode
    from manipla.agents.kernels import joint_mover
    from manipla.agents.transport import InProcessBus
    from manipla.agents.runlog import RunLog

    ecp = Agent("ecp1", Role.ECP, joint_mover("edp1", [0.0] * 5, mp="mp", deadline=deadline), period=0.002)
    ecp.attach(InProcessBus(), RunLog(), clock=lambda: ecp.ctx.now)
    ecp.transition("configure")
    ecp.transition("activate")
    assert ecp.receive(encode("mp", "heartbeat/mp", 1, 0.0, Heartbeat("active", "supervise")))
    return ecp


@pytest.mark.parametrize("stall, lost_at", [(0.5, 0.602), (0.04, 0.2)])
def test_a_watcher_that_stalled_counts_its_peers_silence_only_while_it_listened(stall, lost_at):
    """Its process stopped for 0.5 s, the ECP does not take its MP for lost the moment it runs
    again (what the MP sent meanwhile may still be on its way in) but STALL_GRACE (0.1 s) later,
    unless a heartbeat has come; a stall shorter than a heartbeat period changes nothing."""
    ecp = _watcher()
    ecp.tick(0.002)
    ecp.stalled(0.002 + stall, stall)
    for t in np.arange(0.002 + stall, 1.0, 0.002):
        ecp.tick(float(t))
        if ecp.current.name == "orphaned":
            break
    assert ecp.current.name == "orphaned" and abs(t - lost_at) < 0.003
