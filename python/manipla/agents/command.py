"""`manipla agents run|demo|status|stop|replay|export|certs|router`: start a described system of agents,
ask a running one for its agents' states or to stop, read a run log back or export it as MCAP, make the certificates
for running one across hosts on mutual TLS, and run the router its hosts connect to."""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import Any, TypedDict


DEMO = "agents/dual_arm_push.yaml"  # under examples/ (see manipla.examples)


def add_parser(sub) -> None:
    p = sub.add_parser("run", help="run a system of agents described in a YAML file")
    p.add_argument("system", help="system file, e.g. examples/agents/supervised_arm.yaml")
    _run_options(p, duration=2.0)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("demo", help="two simulated arms reach together, then one pushes a block with 20 N")
    p.add_argument(
        "--system",
        default=None,
        help=f"the demo's system file (default: examples/{DEMO}, from $MANIPLA_EXAMPLES or the checkout)",
    )
    _run_options(p, duration=30.0)
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("status", help="query every agent of a running Zenoh system for its state")
    _reach_options(p)
    p.add_argument("--json", action="store_true", help="the snapshots as JSON")
    p.set_defaults(func=cmd_status)

    p = sub.add_parser("stop", help="ask the UI agent of a running Zenoh system to stop the task")
    _reach_options(p)
    p.add_argument("--ui", default="ui", help="the UI agent's name")
    p.set_defaults(func=cmd_stop)

    p = sub.add_parser("replay", help="print a run log's timeline; --check AGENT re-feeds its inputs to a fresh kernel")
    p.add_argument("log", help="a run log (JSON lines), e.g. agents-log/run.jsonl")
    p.add_argument("--agent", help="only this agent's events")
    p.add_argument("--messages", action="store_true", help="every message too, not only their counts")
    p.add_argument(
        "--check",
        metavar="AGENT",
        help="replay AGENT (an MP, ECP or UI: from an in-process run's log, "
        "or from the log of the Zenoh process that ran it) and compare its "
        "outputs with the logged ones",
    )
    p.add_argument("--system", help="the system file, if the log does not start with it")
    p.set_defaults(func=cmd_replay)

    p = sub.add_parser("export", help="a run log as an MCAP file, for Foxglove and the mcap library")
    p.add_argument("log", help="a run log (JSON lines), e.g. agents-log/run.jsonl")
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="the MCAP file to write, e.g. run.mcap")
    p.add_argument("--json", action="store_true", help="only JSON: the channels with their schemas and message counts")
    p.set_defaults(func=cmd_export)

    p = sub.add_parser("certs", help="make a CA and a key and certificate per agent group, for Zenoh's mutual TLS")
    p.add_argument(
        "--out", required=True, metavar="DIR", help="the folder to write them in (ca.pem, ca.key, NAME.pem, NAME.key)"
    )
    p.add_argument(
        "--group",
        action="append",
        default=[],
        metavar="NAME",
        help="an identity to certify (repeat): a process group of the system file, or router, operator",
    )
    p.add_argument(
        "--days", type=int, default=365, help="how long the certificates are valid (the CA: at least ten years)"
    )
    p.add_argument(
        "--new-ca",
        action="store_true",
        help="make a new CA even if DIR has one (every certificate the old one signed stops being accepted)",
    )
    p.add_argument("--json", action="store_true", help="what was written, as JSON")
    p.set_defaults(func=cmd_certs)

    p = sub.add_parser("router", help="run the Zenoh router of a system's hosts, with its TLS and access control")
    p.add_argument("system", help="the system file (its zenoh section: prefix, tls)")
    p.add_argument(
        "--listen",
        action="append",
        required=True,
        metavar="ENDPOINT",
        help="where the router listens, e.g. tls/0.0.0.0:7447 (repeat for more)",
    )
    p.add_argument(
        "--print-config",
        action="store_true",
        help="print the router's Zenoh configuration (for zenohd -c FILE) instead of running it",
    )
    p.add_argument(
        "--json", action="store_true", help="say where it listens as JSON (--print-config always prints JSON)"
    )
    p.set_defaults(func=cmd_router)


def _run_options(p, duration: float) -> None:
    p.add_argument(
        "--transport",
        choices=["inprocess", "zenoh"],
        default="inprocess",
        help="inprocess: one process, lock-stepped and deterministic; zenoh: a process per agent (or process group)",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=duration,
        help="seconds to run at most (simulated in-process, wall clock on Zenoh); a system with a UI "
        "ends when its task does, and a task not done by then fails the run",
    )
    p.add_argument("--log-dir", default="agents-log", help="where the run logs go (JSON lines)")
    p.add_argument("--json", action="store_true", help="machine-readable summary")
    p.add_argument(
        "--mcap", metavar="FILE", help="in-process: also write the run log as MCAP to FILE (as agents export does)"
    )
    p.add_argument(
        "--realtime",
        action="store_true",
        help="with zenoh: every agent process's threads SCHED_FIFO (as realtime_priority: true)",
    )
    p.add_argument(
        "--wake-latency-us",
        type=int,
        metavar="US",
        help="with zenoh: hold the CPUs' wake-up latency at most US µs (as wake_latency_us)",
    )
    p.add_argument(
        "--groups",
        metavar="G1,G2",
        help="with zenoh: start only these process groups, this host's share of the system; the "
        "others run elsewhere, every group a client of the system file's router",
    )


def _realtime_overrides(args: argparse.Namespace) -> dict[str, bool | int]:
    overrides: dict[str, bool | int] = {}
    if args.realtime:
        overrides["realtime_priority"] = True
    if args.wake_latency_us is not None:
        from .wake_latency import check

        try:
            overrides["wake_latency_us"] = check(args.wake_latency_us)
        except ValueError as exc:
            raise ValueError(f"--wake-latency-us: {exc}") from None
    if overrides and args.transport == "inprocess":
        raise ValueError(
            "--realtime and --wake-latency-us apply to --transport zenoh only: in-process, "
            "agents run lock-stepped with simulated time, not against the wall clock"
        )
    if args.groups is not None and args.transport == "inprocess":
        raise ValueError("--groups applies to --transport zenoh only: in-process, every agent runs here")
    return overrides


def _reach_options(p) -> None:
    p.add_argument(
        "--log-dir", default="agents-log", help="the running system's log folder (it records how to reach it)"
    )
    p.add_argument(
        "--connect", action="append", help="an endpoint to reach the system at instead, e.g. tcp/127.0.0.1:7447"
    )
    p.add_argument("--mode", choices=["peer", "client"], default="peer", help="with --connect: this session's mode")
    p.add_argument("--prefix", default="manipla", help="with --connect: the system's key prefix")
    p.add_argument(
        "--system",
        help="reach the system this file describes (its zenoh section: where, and with TLS as the operator) instead",
    )
    p.add_argument("--timeout", type=float, default=2.0, help="seconds to wait for answers")


def _settings(args: argparse.Namespace):
    from .status import load_settings, operator
    from .zenoh_settings import ZenohSettings

    if args.system:
        from .access import of_system
        from .launcher import load_system, zenoh_settings

        data = load_system(args.system)
        settings = zenoh_settings(data, Path(args.system))
        return operator(settings, None if settings.tls is None else of_system(data, settings.prefix))
    if args.connect:
        return operator(ZenohSettings.parse({"mode": args.mode, "connect": args.connect, "prefix": args.prefix}))
    return load_settings(Path(args.log_dir))


def cmd_status(args: argparse.Namespace) -> int:
    from .status import query_states, table

    states = query_states(_settings(args), timeout=args.timeout)
    print(json.dumps(states, indent=2) if args.json else (table(states) if states else "no agent answered"))
    return 0 if states else 1


def cmd_stop(args: argparse.Namespace) -> int:
    from .messages import Command
    from .status import request

    answer = request(_settings(args), args.ui, Command("stop"), timeout=args.timeout)
    print(f"{args.ui}: {answer}")
    return 0 if answer == "accepted" else 1


def cmd_replay(args: argparse.Namespace) -> int:
    from .launcher import load_system
    from .replay import replay, timeline
    from .runlog import read

    log = read(args.log)
    for line in timeline(log, agent=args.agent, messages=args.messages):
        print(line)
    if not args.check:
        return 0
    result = replay(log, args.check, load_system(args.system) if args.system else None)
    if result.identical:
        print(f"replay of {args.check}: {result.compared} outputs, identical to the log")
        return 0
    for missing in result.unlogged_inputs[:3]:
        print(f"replay of {args.check}: input not in the log (too big): {missing}")
    print(f"replay of {args.check}: {result.mismatch or 'incomplete inputs'} ({result.compared} matched before)")
    return 1


def cmd_export(args: argparse.Namespace) -> int:
    from .mcap_export import export
    from .runlog import read

    try:
        log = read(args.log)
    except (OSError, UnicodeError) as exc:
        raise ValueError(f"LOG: cannot read {args.log}: {exc}") from None
    except ValueError as exc:
        raise ValueError(f"LOG: {exc}") from None
    channels = export(log, args.output, source=Path(args.log).name)
    if args.json:
        print(
            json.dumps(
                {
                    "output": args.output,
                    "entries": len(log.entries),
                    "channels": [{"topic": t, "schema": schema, "messages": n} for t, (schema, n) in channels.items()],
                },
                indent=2,
            )
        )
        return 0
    print(f"{args.output}: {len(log.entries)} entries as {len(channels)} channels")
    for topic, (schema, n) in channels.items():
        print(f"  {topic} ({schema}) ×{n}")
    return 0


def cmd_certs(args: argparse.Namespace) -> int:
    from .certs import make

    ca, made, issued = make(Path(args.out), args.group, args.days, new_ca=args.new_ca)
    rows = [
        {"name": i.name, "certificate": str(i.certificate), "key": str(i.key), "expires": i.expires.isoformat()}
        for i in issued
    ]
    if args.json:
        print(
            json.dumps(
                {
                    "ca": {
                        "certificate": str(ca.certificate),
                        "key": str(ca.key),
                        "created": made,
                        "expires": ca.expires.isoformat(),
                    },
                    "groups": rows,
                },
                indent=2,
            )
        )
        return 0
    print(f"CA {'made' if made else 'kept'}: {ca.certificate} (its key {ca.key}), valid until {ca.expires:%Y-%m-%d}")
    for row, item in zip(rows, issued):
        print(f"{row['name']}: {row['certificate']}, {row['key']} (0600), valid until {item.expires:%Y-%m-%d}")
    return 0


def cmd_router(args: argparse.Namespace) -> int:
    from .router import router_entries, run_router

    entries = router_entries(Path(args.system), args.listen)
    if args.print_config:
        print(json.dumps(entries, indent=2))
        return 0
    announce = (lambda _: print(json.dumps({"listening": args.listen}), flush=True)) if args.json else print
    return run_router(entries, args.listen, status=announce)


TASK_DONE = re.compile(r"\breports task done\b")


def _groups(args: argparse.Namespace) -> list[str] | None:
    """The process groups of --groups, or None for all."""
    if getattr(args, "groups", None) is None:
        return None
    names = [g.strip() for g in args.groups.split(",") if g.strip()]
    if not names:
        raise ValueError("--groups: name at least one process group")
    return names


def _unfinished_task(data: dict, log_dir: Path, transport: str, only: list[str] | None = None) -> str | None:
    """For a system with a UI run here: why its task did not end done (the UI notes the MP's final
    report), or None when it did. A system without a UI (here) has no task to finish."""
    from .runlog import read as read_log

    uis = [
        s["name"] for s in data["agents"] if s["role"] == "UI" and (only is None or s.get("process", s["name"]) in only)
    ]
    if not uis:
        return None
    logs = (
        [log_dir / "run.jsonl"]
        if transport == "inprocess"
        else [log_dir / f"{s.get('process', s['name'])}.jsonl" for s in data["agents"] if s["role"] == "UI"]
    )
    notes = [
        e["text"]
        for path in logs
        if path.exists()
        for e in read_log(path).entries
        if e["kind"] == "note" and e.get("agent") in uis
    ]
    if any(TASK_DONE.search(text) for text in notes):
        return None
    last = notes[-1].strip() if notes else "nothing"
    return f"the task did not finish: the UI never saw the MP report it done (its last line: {last})"


def cmd_demo(args: argparse.Namespace) -> int:
    """The run command on the shipped dual-arm system, with its timeline."""
    from manipla.examples import example

    args.system = str(example(DEMO, args.system, "--system"))
    code = cmd_run(args)
    if not args.json and args.transport == "inprocess":  # over Zenoh the UI's process printed them
        for e in map(json.loads, (Path(args.log_dir) / "run.jsonl").read_text().splitlines()):
            if e["kind"] == "note":
                print(e["text"])
    return code


class RunSummary(TypedDict, total=False):
    """What `agents run` prints (as JSON with --json): in-process, the agents' states and the log's
    counts; over Zenoh, the processes' exit codes and the endpoints listened on."""

    transport: str
    agents: dict[str, str]
    switches: int
    messages: int
    exit_codes: dict[str, int]
    listening: list[str]
    faults: list[dict[str, Any]]  # the run log's fault entries, as logged
    problems: list[str]
    log: str
    mcap: str


def cmd_run(args: argparse.Namespace) -> int:
    from .launcher import load_system, run_in_process, run_zenoh
    from .runlog import FRAME_PAYLOAD_LIMIT, PAYLOAD_LIMIT
    from .runlog import read as read_log

    if not 0 < args.duration < float("inf"):
        raise ValueError(f"--duration must be a positive number of seconds, got {args.duration}")
    if args.mcap and args.transport != "inprocess":
        raise ValueError(
            "--mcap applies to --transport inprocess only: over Zenoh each process writes a log of "
            "its own; export each with manipla agents export LOG -o FILE"
        )
    log_dir = Path(args.log_dir)
    overrides = _realtime_overrides(args)
    data = load_system(args.system)
    if args.transport == "inprocess":
        log_dir.mkdir(parents=True, exist_ok=True)
        # a run exported as MCAP keeps its camera frames whole, so the export can hold them
        system = run_in_process(
            data, args.duration, log_dir / "run.jsonl", FRAME_PAYLOAD_LIMIT if args.mcap else PAYLOAD_LIMIT
        )
        summary: RunSummary = {
            "transport": "inprocess",
            "agents": {n: a.state.value for n, a in system.agents.items()},
            "switches": len(system.log.of_kind("switch")),
            "faults": system.log.of_kind("fault"),
            "messages": len(system.log.of_kind("message")),
            "log": str(log_dir / "run.jsonl"),
        }
        if args.mcap:
            from .mcap_export import export

            export(read_log(log_dir / "run.jsonl"), args.mcap, source="run.jsonl", argument="--mcap")
            summary["mcap"] = args.mcap
    else:

        def status(line: str) -> None:
            if not args.json:
                print(f"\r{line}", end="", file=sys.stderr, flush=True)

        listening: list[str] = []

        def on_listen(endpoints: list[str]) -> None:
            listening.extend(endpoints)
            if not args.json:
                print(
                    f"listening on {', '.join(endpoints) or 'nothing (clients of a router)'}",
                    file=sys.stderr,
                    flush=True,
                )

        codes = run_zenoh(
            Path(args.system),
            args.duration,
            log_dir,
            status=status,
            overrides=overrides,
            on_listen=on_listen,
            only=_groups(args),
        )
        if not args.json:
            print(file=sys.stderr)
        faults: list[dict[str, Any]] = []
        problems: list[str] = []
        for name, code in codes.items():
            path = log_dir / f"{name}.jsonl"
            if path.exists():
                log = read_log(path)
                faults += [e for e in log.entries if e["kind"] == "fault"]
                problems += log.problems
            if code != 0:
                problems.append(f"process {name} exited with code {code}")
        summary = {
            "transport": "zenoh",
            "exit_codes": codes,
            "faults": faults,
            "problems": problems,
            "listening": listening,
            "log": str(log_dir),
        }
    unfinished = _unfinished_task(data, log_dir, args.transport, _groups(args))
    if unfinished:
        summary.setdefault("problems", []).append(unfinished)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(
            f"{args.transport}: {summary.get('agents') or summary.get('exit_codes')}; "
            f"{len(summary['faults'])} fault(s); logs in {summary['log']}"
            + (f", as MCAP in {summary['mcap']}" if "mcap" in summary else "")
        )
        for fault in summary["faults"]:
            print(f"  fault at t={fault['t']:.3f}: {fault.get('agent')}: {fault['reason']}")
        for problem in summary.get("problems", []):
            print(f"  {problem}")
    return 0 if not summary["faults"] and not summary.get("problems") else 1
