"""Fixture plans executed through the agents: executed vs planned makespan, feed hold, unsupported
cutting, and per fault kind how long detection and the tool's stop took.

    python benchmarks/fixture_run.py [--tolerance MM] [--zenoh]
    python benchmarks/fixture_run.py --suite generated [--seed 16] [--count 32] [--fault-plans 3]

Runs the shipped plans (examples/fixture/*_plan.json) with the plan file's support rule and with
`--tolerance` mm more (default 9: enough for the stabiliser's gaps, to see a whole run), then each
fault kind on the drilling plan. With --zenoh, each shipped plan also runs with each ECP in a
process of its own over Zenoh on loopback (the agents' clock at 5 times the wall clock), beside
the in-process run.

--suite generated plans the fixture benchmark's seeded outlines (tests/fixture/outlines.py, as
benchmarks/fixture_outlines.py does), writes each plan file to a temporary folder, reads it back
with the run's plan reader and runs it in this process with the plan file's support rule. Per
workpiece: the plan's status and planning time, then the run as for the shipped plans; then how
many runs finished, the median executed / planned tool end of those, and the unsupported cutting
in all. Then each fault kind on --fault-plans of the plans (those that finished first, then those
whose run went on longest), timed from the plan's own steps as the drilling plan's faults are
(`faults_for`), each only if it comes 6 s or more before the unfaulted run ended (a stall's hold
is 5 s). Planning takes most of the time; the figures change with the planner.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "python"))

from manipla.fixture.execute.faults import parse  # noqa: E402
from manipla.fixture.execute.planread import Plan, PlanError, load  # noqa: E402
from manipla.fixture.execute.result import RunStatus  # noqa: E402
from manipla.fixture.execute.run import agent_names, execute  # noqa: E402
from manipla.fixture.execute.zenoh_run import execute_over_zenoh  # noqa: E402
from manipla.fixture.planfile import save_plan  # noqa: E402

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "fixture"
FAULTS = (
    "head-no-lock:0@33+6",
    "pkm-stall:0@32+3",
    "base-miss-pin:0@90+10",
    "lost-agent:ecp_head1@20",
    "lost-agent:ecp_pkm0@32+4",
)


def row(name: str, r) -> str:
    end = "—" if r.tool_end is None else f"{r.tool_end:.1f}"
    return (
        f"{name:<24} {r.status.value:<10} {end:>9} {r.planned_tool_end:>9.1f} {r.feed_hold:>8.1f} "
        f"{r.unsupported:>8.1f} {r.tool_u:>7.0f}/{r.path_length:.0f} {r.wall_time:>6.1f}"
    )


HEADER = (
    f"{'plan':<24} {'status':<10} {'tool end':>9} {'planned':>9} {'hold s':>8} {'unsup s':>8} "
    f"{'mm done':>12} {'wall s':>6}"
)


def fault_rows(title: str, plan: Plan, specs) -> None:
    """Each fault of `specs` injected alone into a run of `plan` cut 30 s after its onset; a row per fault
    the run found."""
    print(f"\n{title:<28} {'step':<10} {'detected s':>10} {'after onset':>11} {'tool stop':>9} {'recovered':>9}")
    for spec in specs:
        fault = parse(spec, plan.robots, agent_names(plan))
        r = execute(plan, (fault,), time_limit=fault.at + 30.0)
        if not r.faults:
            print(f"{spec:<28} not detected: run {r.status.value} at {r.end:.1f} s")
        for f in r.faults:
            back = "never" if f.recovered is None else f"{f.recovered:.1f}"
            stop = "—" if f.stop_delay is None else f"{f.stop_delay:.2f}"
            print(f"{spec:<28} {f.step:<10} {f.detected:>10.1f} {f.detected - fault.at:>11.1f} {stop:>9} {back:>9}")


def faults_for(plan: Plan) -> list[str]:
    """One fault per kind, timed from robot 0's steps as FAULTS is on the drilling plan (where this gives
    FAULTS): the head's second lock failing from 2 s before it begins, for 6 s; the PKM stalled from 0.5 s
    after it leaves its first support, for 3 s; the base's first landing after a move off its pin from
    4 s before it docks, for 10 s; the last robot's head ECP lost at 20 s; robot 0's PKM ECP lost as its PKM
    leaves its first support and started again 4 s later."""
    own = plan.of_robot(0)
    specs = []
    if len(own) > 1:
        specs += [
            f"head-no-lock:0@{round(own[1].h[0] - plan.lock_time - 2.0):g}+6",
            f"pkm-stall:0@{round(own[0].p[1] + 0.5):g}+3",
        ]
    moved = next((s for s in own if s.pivots), None)
    if moved is not None:
        specs.append(f"base-miss-pin:0@{round(moved.b[0] - 4.0):g}+10")
    restart = [f"lost-agent:ecp_pkm0@{round(own[0].p[1] + 0.5):g}+4"] if own else []
    return specs + [f"lost-agent:ecp_head{plan.robots - 1}@20"] + restart


def stall_place(r, data: dict) -> str:
    """Where a stalled run holds its tool, against the plan file's own list of missing support
    (motion.tool.missing): "gap" within 3 mm of a listed stretch (the plan lacks support there, the run
    rightly holds; the timeline samples every 2 mm), "SUPPORTED" elsewhere (the plan claims support
    where the run found none)."""
    if r.status is not RunStatus.STALLED:
        return ""
    near = any(
        m.get("from_u", m.get("u", 0.0)) - 3.0 <= r.tool_u <= m.get("to_u", m.get("u", 0.0)) + 3.0
        for m in data["motion"].get("tool", {}).get("missing", [])
    )
    return "gap" if near else "SUPPORTED"


def generated(seed: int, count: int, fault_plans: int) -> None:
    """The generated suite: plan each outline, write and read back its plan file, run it (module doc)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import fixture_outlines

    print(f"machine: {platform.machine()}; seed {seed}, {count} outlines; plan s: planning wall time")
    print(f"{HEADER} {'plan':<9} {'plan s':>6} stall at")
    runs, places = [], []
    plan_status: dict[str, int] = {}
    with tempfile.TemporaryDirectory() as folder:
        for o in fixture_outlines.OUTLINES.outlines(seed, count):
            fp, data, t_plan, _ = fixture_outlines.plan_workpiece(o.workpiece())
            plan_status[fp.status] = plan_status.get(fp.status, 0) + 1
            path = Path(folder) / f"{o.name}_plan.json"
            save_plan(data, path)
            try:
                plan = load(path)
            except PlanError as e:
                print(f"{o.name:<24} not run: {e}  {fp.status:<9} {t_plan:>6.1f}", flush=True)
                continue
            r = execute(plan)
            runs.append((plan, r))
            place = stall_place(r, data)
            places.append(place)
            print(f"{row(o.name, r)} {fp.status:<9} {t_plan:>6.1f} {place}", flush=True)
    results = [r for _, r in runs]
    ratios = [r.tool_end / r.planned_tool_end for r in results if r.status is RunStatus.FINISHED and r.tool_end]
    by = {s.value: sum(r.status is s for r in results) for s in RunStatus}
    print("\nplans: " + ", ".join(f"{n} {k}" for k, n in plan_status.items()))
    print(
        f"ran {len(runs)} of {count} plans: "
        + ", ".join(f"{n} {k}" for k, n in by.items() if n)
        + (
            f"; executed / planned tool end of the finished: median {statistics.median(ratios):.3f}, "
            f"{min(ratios):.3f}–{max(ratios):.3f}"
            if ratios
            else ""
        )
        + f"; unsupported cutting {sum(r.unsupported for r in results):.1f} s in all; stalls where the plan "
        f"lists no gap: {places.count('SUPPORTED')}"
    )
    # faults on the runs that finished, then on those that went on longest, each fault before the run ended
    for plan, r in sorted(runs, key=lambda pr: (pr[1].status is not RunStatus.FINISHED, -pr[1].end))[:fault_plans]:
        specs = [f for f in faults_for(plan) if parse(f, plan.robots, agent_names(plan)).at < r.end - 6.0]
        if specs:
            fault_rows(f"fault ({plan.name})", plan, specs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tolerance", type=float, default=9.0)
    ap.add_argument("--zenoh", action="store_true", help="also run each shipped plan over Zenoh")
    ap.add_argument("--suite", choices=("shipped", "generated"), default="shipped")
    ap.add_argument("--seed", type=int, default=16, help="of the generated suite")
    ap.add_argument("--count", type=int, default=32, help="outlines in the generated suite")
    ap.add_argument("--fault-plans", type=int, default=3, help="generated plans to run each fault kind on")
    args = ap.parse_args()
    if args.suite == "generated":
        generated(args.seed, args.count, args.fault_plans)
        return
    print(HEADER)
    for path in sorted(EXAMPLES.glob("*_plan.json")):
        plan = load(path)
        for tol in (0.0, args.tolerance):
            print(row(f"{plan.name} +{tol:g} mm", execute(plan, tolerance=tol)))
        if args.zenoh:
            with tempfile.TemporaryDirectory() as folder:
                print(
                    row(
                        f"{plan.name} +0 mm, Zenoh", execute_over_zenoh(plan, path, log_path=Path(folder) / "run.jsonl")
                    )
                )
    fault_rows("fault (drilling)", load(EXAMPLES / "drilling_plan.json"), FAULTS)


if __name__ == "__main__":
    main()
