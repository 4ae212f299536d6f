"""One process of a distributed system on the Zenoh transport (started by the launcher).

    python -m manipla.agents.process SYSTEM.yaml GROUP [--listen tcp/127.0.0.1:PORT] --connect tcp/127.0.0.1:PORT

GROUP is a `process` name of the system file, or an agent's name (an agent
is its own group unless it names one). The group's agents share one
wall-clock loop and the world of the arms their EDPs drive; each answers
state queries and requests; a UI's lines are printed here. The process draws
its session (messages.new_session) as it starts, so its agents' sequence
numbers start afresh. Its log starts with the system file and holds
every input of its MPs, ECPs and UIs with the time of each tick
(Agent.record_inputs), so that any of them can be replayed. With the system file's zenoh.tls the session presents
the group's certificate and enforces the system's access control (see
access) on what it receives.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from dataclasses import replace
from pathlib import Path

from .agent import Role
from .access import of_system
from .launcher import (
    SystemFileError,
    cycle_of,
    build_agent,
    build_world,
    clock_skew,
    groups,
    load_system,
    time_scale,
    zenoh_settings,
)
from .lifecycle import State
from .messages import new_session
from .realtime import RealtimeRunner
from .runlog import RunLog
from .wake_latency import check as check_wake_latency
from .zenoh_settings import MODES, ZenohSettings
from .zenoh_transport import ZenohTransport, settings_config


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("system")
    parser.add_argument("group")
    parser.add_argument(
        "--listen", action="append", default=[], help="where this process's session listens (nowhere unless given)"
    )
    parser.add_argument("--connect", action="append", required=True)
    parser.add_argument("--mode", choices=MODES, default="peer")
    parser.add_argument("--prefix", default="manipla")
    parser.add_argument("--duration", type=float, default=5.0)
    parser.add_argument("--log", default=None)
    parser.add_argument("--realtime", action="store_true", help="SCHED_FIFO whatever the system file says")
    parser.add_argument("--wake-latency-us", type=int, help="instead of the system file's wake_latency_us")
    args = parser.parse_args()
    try:
        data = load_system(args.system)
        specs = groups(data).get(args.group)
        if specs is None:
            raise SystemFileError(f"no process group or agent {args.group!r} in {args.system}")
        arms = [s["name"] for s in specs if s["role"] == "EDP"]
        world = build_world(data, arms) if arms else None
        agents = [build_agent(s, world, wall_clock=True) for s in specs]
        session = new_session()
        for agent in agents:
            agent.session, agent.max_skew = session, clock_skew(data)
        settings, access = _settings(args, data)
        wake = data.get("wake_latency_us") if args.wake_latency_us is None else args.wake_latency_us
        runner_options = {
            "cycle": cycle_of(data),
            "worlds": [] if world is None else [world],
            "time_scale": time_scale(data),
            "realtime_priority": args.realtime or bool(data.get("realtime_priority", False)),
            "wake_latency_us": None if wake is None else check_wake_latency(wake),
        }
        log = RunLog(args.log)
    except (ValueError, OSError) as exc:  # SystemFileError, a world, kernel or log that cannot be made
        print(f"process {args.group}: {exc}", file=sys.stderr)
        return 2
    transport = ZenohTransport(settings_config(settings, access), prefix=settings.prefix)
    try:  # a session left open keeps the interpreter alive: close it whatever happens
        log.write("system", time.time(), spec=data, group=args.group)
        return _run(agents, transport, log, args.duration, runner_options)
    except ValueError as exc:
        print(f"process {args.group}: {exc}", file=sys.stderr)
        return 2
    finally:
        transport.close()


def _settings(args: argparse.Namespace, data: dict) -> tuple[ZenohSettings, dict | None]:
    """This process's session: the endpoints it was given, and the system file's TLS as its
    group, with the system's access control."""
    settings = ZenohSettings.parse(
        {"mode": args.mode, "listen": args.listen, "connect": args.connect, "prefix": args.prefix}
    )
    tls = zenoh_settings(data, Path(args.system)).tls
    if tls is None:
        return settings, None
    tls.check(args.group)
    return replace(settings, tls=tls, identity=args.group), of_system(data, settings.prefix)


def _run(agents, transport, log: RunLog, duration: float, runner_options: dict) -> int:
    runner = RealtimeRunner(agents, transport, log=log, **runner_options)
    for agent in agents:
        transport.announce(agent.name)
        transport.serve(agent)
        transport.watch(list(agent.kernel.watch), agent.token_lost)
        if agent.role is Role.UI:
            agent.on_note = lambda text: print(text, flush=True)
    # SIGTERM from the launcher, SIGINT from a Ctrl-C at the terminal (it reaches every process of the
    # group): both end the loop, and the agents then leave in order.
    signal.signal(signal.SIGTERM, lambda *_: runner.stop())
    signal.signal(signal.SIGINT, lambda *_: runner.stop())
    try:
        runner.start()
        for agent in agents:
            if agent.role not in (Role.EDP, Role.VSP):  # they read the world too: not replayable from a log
                agent.record_inputs()
        uis = [a for a in agents if a.role is Role.UI]
        runner.run(duration, until=lambda _: bool(uis) and all(a.current is None for a in uis))
        for agent in agents:
            if agent.state is not State.FINALIZED:
                agent.transition("shutdown")  # says goodbye on its heartbeat topic
        time.sleep(0.05)  # let the goodbye leave before the liveliness token does
    finally:
        log.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
