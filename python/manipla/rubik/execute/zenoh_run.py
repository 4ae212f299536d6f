"""Run a Rubik plan with each arm's ECP in a process of its own, over Zenoh on loopback.

This process hosts the cell: the MuJoCo world, both EDPs (they drive one
world), the cube camera VSP (looking on a thread of its own: a look takes
seconds of rendering) and the MP (which keeps the record of every step, as
in-process).
Each ECP runs in a child process (manipla.agents.process) built from a
system file written to the log folder, so every order, report and state
between an ECP and the rest crosses Zenoh. Nothing listens beyond
loopback; each process's Zenoh session connects only to the others'.

The agents' clock runs at `time_scale` of the wall clock (every process
reads the same scaled host clock): the world steps one cycle per cycle of
the agents, so a simulation that cannot keep real time still sees the
plan's motions at their planned speed. Times in the result are seconds of
that clock, counted from the MP's first step, as in-process.
"""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

import yaml

from ...agents import Agent, Role
from ...agents.launcher import die_with_parent, free_port, process_argv, end_parent_run, zenoh_settings
from ...agents.messages import new_session
from ...agents.realtime import RealtimeRunner
from ...agents.runlog import RunLog
from ...agents.skill_mp import plan_sequencer
from ...agents.zenoh_transport import ZenohTransport, settings_config
from ..cell import Cell
from ..costs import CostModel
from .edp import cell_edp
from .run import CYCLE, VISION, RunResult, VisionSettings, planned_offset, finish_result, orders
from .world import CellWorld

STARTUP = 60.0  # s of the agents' clock the MP and the EDPs wait for the ECPs' processes
DEADLINE = 1.0  # s a peer may stay silent (Zenoh's start-up jitter exceeds 0.2 s on a busy host)


def ecp_system(cell: Cell, costs: CostModel, open_gap: float, scale: float) -> dict:
    """The system file of the ECPs' processes: one process group per arm."""
    agents = []
    for arm in cell.arms:
        limits = arm.robot.limits
        agents.append(
            {
                "name": f"ecp_{arm.name}",
                "role": "ECP",
                "kernel": "manipla.agents.skill_ecp:skill_ecp",
                "process": f"arm_{arm.name}",
                "period_s": CYCLE,
                "startup_s": STARTUP,
                "args": {
                    "me": f"ecp_{arm.name}",
                    "edp": f"edp_{arm.name}",
                    "velocity": (limits.velocity * costs.speed).tolist(),
                    "acceleration": (limits.acceleration * costs.acceleration).tolist(),
                    "open_gap": open_gap,
                    "mp": "mp",
                    "deadline": DEADLINE,
                },
            }
        )
    return {"cycle_s": CYCLE, "time_scale": scale, "agents": agents}


def execute_over_zenoh(
    plan: dict,
    cell: Cell,
    log_dir: Path,
    time_scale: float = 0.5,
    costs: CostModel = CostModel(),
    time_limit: float | None = None,
    progress=None,
    world: CellWorld | None = None,
    vision: VisionSettings | None = None,
) -> RunResult:
    """Run the plan (to its end, its first failure or the time limit: 1.5× the planned time plus
    10 s unless given, in seconds of the agents' clock); `progress(time, step_index)` about every
    second of that clock. The ECPs' logs and system file are left in `log_dir`. `world`: the cell
    to run in (default: a fresh one with the cube where and as the plan expects it)."""
    started = time.perf_counter()
    log_dir.mkdir(parents=True, exist_ok=True)
    world = world or CellWorld.build(cell, plan["facelets"], cube_offset=planned_offset(plan, cell))
    steps = orders(plan, cell)
    planned = max((s.start + s.duration for s in steps), default=0.0)
    limit = 1.5 * planned + 10.0 if time_limit is None else time_limit
    data = ecp_system(cell, costs, 2 * world.grippers[0].fingers.open_half_gap, time_scale)
    system_file = log_dir / "ecps.yaml"
    system_file.write_text(yaml.safe_dump(data, sort_keys=False))
    groups = [spec["process"] for spec in data["agents"]]
    sessions = zenoh_settings(data, system_file).sessions(free_port, groups)
    agents = _cell_agents(plan, cell, world, steps, vision or VisionSettings())
    transport = ZenohTransport(settings_config(sessions.launcher), prefix=sessions.launcher.prefix)
    log = RunLog(log_dir / "cell.jsonl", messages=False)
    runner = RealtimeRunner(
        agents, transport, cycle=CYCLE, log=log, worlds=[world], time_scale=time_scale, worlds_keep_time=True
    )
    children: dict[str, subprocess.Popen] = {}
    errors = {g: (log_dir / f"{g}.err").open("w") for g in groups}  # what a child says goes there
    mp = agents[0]
    try:
        _serve(agents, transport)
        runner.start()
        for g in groups:  # the ECPs' time limit: the startup wait and the run, with a margin
            argv = process_argv(system_file, g, sessions.groups[g], STARTUP + limit + 10.0, log_dir / f"{g}.jsonl")
            children[g] = subprocess.Popen(
                argv, preexec_fn=die_with_parent(os.getpid()), stdout=subprocess.DEVNULL, stderr=errors[g]
            )
        finished, clock = _run(runner, mp, limit, progress)
    finally:
        end_parent_run(children, errors, agents, transport, log)
    origin = _origin(mp, steps)
    return finish_result(
        plan,
        steps,
        mp,
        world,
        finished,
        planned,
        clock - (origin or clock),
        time.perf_counter() - started,
        origin or 0.0,
    )


def _cell_agents(plan: dict, cell: Cell, world: CellWorld, steps, vision: VisionSettings) -> list[Agent]:
    """The MP, both EDPs and the cube camera, each watching its peers with the start-up wait for the ECPs."""
    from ...vision.vsp import cube_camera_vsp

    names = [arm.name for arm in cell.arms]
    ecps = {i: f"ecp_{n}" for i, n in enumerate(names)}
    edps = {i: f"edp_{n}" for i, n in enumerate(names)}
    mp = Agent(
        "mp",
        Role.MP,
        plan_sequencer(steps, ecps, [*ecps.values(), *edps.values(), VISION], deadline=DEADLINE, vision=VISION),
        period=CYCLE,
    )
    camera = Agent(
        VISION, Role.VSP, cube_camera_vsp(VISION, world, vision.lighting, vision.noise, wall_clock=True), period=CYCLE
    )
    agents = [mp, camera] + [
        Agent(edps[i], Role.EDP, cell_edp(edps[i], i, world, ecp=ecps[i], deadline=DEADLINE), period=CYCLE)
        for i in range(len(names))
    ]
    session = new_session()
    for agent in agents:
        agent.kernel.startup = STARTUP
        agent.session = session
    return agents


def _serve(agents: list[Agent], transport: ZenohTransport) -> None:
    for agent in agents:
        transport.announce(agent.name)
        transport.serve(agent)
        transport.watch(list(agent.kernel.watch), agent.token_lost)


def _run(runner: RealtimeRunner, mp: Agent, limit: float, progress) -> tuple[bool, float]:
    """Run until the MP has finished (or is safe) or the limit has passed since the MP began
    the plan; (finished, the agents' clock at the end)."""
    shown = -1.0  # when progress was last shown
    began: float | None = None  # when the MP began the plan

    def done(_) -> bool:
        nonlocal shown, began
        now = mp.ctx.now
        if began is None and mp.current is not None and mp.current.name != "wait_ready":
            began = now
        if progress is not None and now - shown >= 1.0:
            shown = now
            progress(now - (began or now), mp.ctx.memory.get("group", 0))
        over = began is not None and now - began > limit
        return over or (mp.current is not None and mp.current.name in ("finished", "safe"))

    runner.run(STARTUP + limit, until=done)
    finished = mp.current is not None and mp.current.name in ("finished", "safe")
    return finished, mp.ctx.now


def _origin(mp: Agent, steps) -> float | None:
    """The agents' clock at the plan's time 0: when the MP took up the first step, less its
    planned start (0 in a plan file)."""
    results = mp.ctx.memory.get("results", {})
    return results[min(results)][0] - steps[min(results)].start if results else None


__all__ = ["ecp_system", "execute_over_zenoh"]
