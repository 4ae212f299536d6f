"""Fixture plans executed through the agents: executed vs planned makespan, feed hold, unsupported
cutting, and per fault kind how long detection and the tool's stop took.

    python benchmarks/fixture_run.py [--tolerance MM] [--zenoh]

Runs the shipped plans (examples/fixture/*_plan.json) with the plan file's support rule and with
`--tolerance` mm more (default 9: enough for the stabiliser's gaps, to see a whole run), then each
fault kind on the drilling plan. With --zenoh, each shipped plan also runs with each ECP in a
process of its own over Zenoh on loopback (the agents' clock at 5 times the wall clock), beside
the in-process run. The generated suite of the fixture benchmark is left out: its plans
come from a planner that is being reworked (its figures would change with it).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "python"))

from manipla.fixture.execute.faults import parse  # noqa: E402
from manipla.fixture.execute.planread import load  # noqa: E402
from manipla.fixture.execute.run import agent_names, execute  # noqa: E402
from manipla.fixture.execute.zenoh_run import execute_over_zenoh  # noqa: E402

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "fixture"
FAULTS = ("head-no-lock:0@33+6", "pkm-stall:0@32+3", "base-miss-pin:0@90+10", "lost-agent:ecp_head1@20")


def row(name: str, r) -> str:
    end = "—" if r.tool_end is None else f"{r.tool_end:.1f}"
    return (f"{name:<24} {r.status.value:<10} {end:>9} {r.planned_tool_end:>9.1f} {r.feed_hold:>8.1f} "
            f"{r.unsupported:>8.1f} {r.tool_u:>7.0f}/{r.path_length:.0f} {r.wall_time:>6.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tolerance", type=float, default=9.0)
    ap.add_argument("--zenoh", action="store_true", help="also run each shipped plan over Zenoh")
    args = ap.parse_args()
    print(f"{'plan':<24} {'status':<10} {'tool end':>9} {'planned':>9} {'hold s':>8} {'unsup s':>8} "
          f"{'mm done':>12} {'wall s':>6}")
    for path in sorted(EXAMPLES.glob("*_plan.json")):
        plan = load(path)
        for tol in (0.0, args.tolerance):
            print(row(f"{plan.name} +{tol:g} mm", execute(plan, tolerance=tol)))
        if args.zenoh:
            with tempfile.TemporaryDirectory() as folder:
                print(row(f"{plan.name} +0 mm, Zenoh", execute_over_zenoh(plan, path, log_path=Path(folder) / "run.jsonl")))
    plan = load(EXAMPLES / "drilling_plan.json")
    print(f"\n{'fault (drilling)':<28} {'step':<10} {'detected s':>10} {'after onset':>11} {'tool stop':>9} "
          f"{'recovered':>9}")
    for spec in FAULTS:
        fault = parse(spec, plan.robots, agent_names(plan))
        r = execute(plan, (fault,), time_limit=fault.at + 30.0)
        for f in r.faults:
            back = "never" if f.recovered is None else f"{f.recovered:.1f}"
            print(f"{spec:<28} {f.step:<10} {f.detected:>10.1f} {f.detected - fault.at:>11.1f} "
                  f"{f.stop_delay:>9.2f} {back:>9}")


if __name__ == "__main__":
    main()
