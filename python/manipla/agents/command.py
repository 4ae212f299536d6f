"""`manipla agents run SYSTEM.yaml`: start a described system of agents."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


DEMO = Path(__file__).resolve().parents[3] / "examples" / "agents" / "dual_arm_push.yaml"


def add_parser(sub) -> None:
    p = sub.add_parser("run", help="run a system of agents described in a YAML file")
    p.add_argument("system", help="system file, e.g. examples/agents/arm_with_supervisor.yaml")
    p.add_argument("--transport", choices=["inprocess", "zenoh"], default="inprocess",
                   help="inprocess: one process, lock-stepped and deterministic; zenoh: a process per agent on loopback")
    p.add_argument("--duration", type=float, default=2.0, help="seconds to run (simulated in-process, wall clock on Zenoh)")
    p.add_argument("--log-dir", default="agents-log", help="where the run logs go (JSON lines)")
    p.add_argument("--json", action="store_true", help="machine-readable summary")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("demo", help="two simulated arms reach together, then one pushes a block with 20 N")
    p.add_argument("--transport", choices=["inprocess", "zenoh"], default="inprocess")
    p.add_argument("--duration", type=float, default=3.0, help="seconds to run")
    p.add_argument("--log-dir", default="agents-log", help="where the run logs go (JSON lines)")
    p.add_argument("--json", action="store_true", help="machine-readable summary")
    p.set_defaults(func=cmd_demo)


def cmd_demo(args: argparse.Namespace) -> int:
    """The run command on the shipped dual-arm system, with its timeline."""
    if not DEMO.is_file():
        raise ValueError(f"the demo system file is missing: {DEMO}")
    args.system = str(DEMO)
    code = cmd_run(args)
    if not args.json:
        logs = sorted(Path(args.log_dir).glob("*.jsonl"))
        switches = [e for path in logs for e in map(json.loads, path.read_text().splitlines())
                    if e["kind"] == "switch" and e["agent"] in ("mp", "ecp2")]
        t0 = min((e["t"] for e in switches), default=0.0)
        for e in sorted(switches, key=lambda e: e["t"]):
            print(f"  {e['t'] - t0:7.3f} s  {e['agent']}: {e['before']} → {e['after']}")
    return code


def cmd_run(args: argparse.Namespace) -> int:
    from .launcher import load_system, run_in_process, run_zenoh

    if not args.duration > 0:
        raise ValueError(f"--duration must be positive, got {args.duration}")
    log_dir = Path(args.log_dir)
    data = load_system(args.system)
    if args.transport == "inprocess":
        log_dir.mkdir(parents=True, exist_ok=True)
        system = run_in_process(data, args.duration, log_dir / "run.jsonl")
        summary = {"transport": "inprocess", "agents": {n: a.state.value for n, a in system.agents.items()},
                   "switches": len(system.log.of_kind("switch")), "faults": system.log.of_kind("fault"),
                   "messages": len(system.log.of_kind("message")), "log": str(log_dir / "run.jsonl")}
    else:
        def status(line: str) -> None:
            if not args.json:
                print(f"\r{line}", end="", file=sys.stderr, flush=True)

        codes = run_zenoh(Path(args.system), args.duration, log_dir, status=status)
        if not args.json:
            print(file=sys.stderr)
        faults = []
        for name in codes:
            path = log_dir / f"{name}.jsonl"
            if path.exists():
                faults += [e for e in map(json.loads, path.read_text().splitlines()) if e["kind"] == "fault"]
        summary = {"transport": "zenoh", "exit_codes": codes, "faults": faults, "log": str(log_dir)}
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{args.transport}: {summary.get('agents') or summary.get('exit_codes')}; "
              f"{len(summary['faults'])} fault(s); logs in {summary['log']}")
        for fault in summary["faults"]:
            print(f"  fault at t={fault['t']:.3f}: {fault.get('agent')}: {fault['reason']}")
    return 0 if not summary["faults"] else 1
