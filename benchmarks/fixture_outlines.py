"""The fixture planner on a seeded suite of generated outlines (tests/fixture/outlines.py).

    python benchmarks/fixture_outlines.py [--seed 16] [--count 32] [--reverse] [--rule seed|centroid]

Why: the shipped examples are three; real CAD outlines bring chamfers,
concave corners and arcs of many short segments. Per workpiece: the plan's
status, heads per metre of tool line, planning time (the whole hierarchy; wall
clock and CPU, the CPU figure less disturbed on a shared machine),
the tool line the plan leaves without a head within d_max, and unsupported
cutting time by the validator (`check_plan`, exact) and by the tests'
independent re-check (`tests/fixture/recheck.py`). --reverse plans each
outline clockwise too and prints the head counts of both directions.
--rule names the support rule (`fixture.support_rule`, docs/fixture.md).
"""

from __future__ import annotations

import argparse
import importlib.util
import platform
import sys
import time
from pathlib import Path

from manipla.fixture.planfile import fixture_to_dict
from manipla.fixture.system import plan_fixture
from manipla.fixture.validate import check_plan
from manipla.fixture.workpiece import workpiece_from_dict

ROOT = Path(__file__).parents[1]


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "tests/fixture" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


RECHECK = _load("recheck")
OUTLINES = _load("outlines")


def plan_workpiece(doc: dict):
    """One workpiece document through the whole hierarchy: the FixturePlan, its plan file's dict (as
    `manipla fixture plan` writes it), the planning time (s) and its CPU time (s)."""
    w = workpiece_from_dict(doc)
    t, cpu = time.perf_counter(), time.process_time()
    fp = plan_fixture(w)
    t_plan, cpu_plan = time.perf_counter() - t, time.process_time() - cpu
    data = fixture_to_dict(fp, w.name)
    data["operation"] = vars(w.operation).copy()
    return fp, data, t_plan, cpu_plan


def measure(doc: dict) -> dict:
    """One workpiece through the whole hierarchy, the validator and the re-check."""
    fp, data, t_plan, cpu_plan = plan_workpiece(doc)
    violations = check_plan(data)
    length = float(fp.heads.analysis.cum[-1])
    return {
        "name": data["name"],
        "status": fp.status,
        "heads": len(fp.heads.heads),
        "per_m": 1000.0 * len(fp.heads.heads) / length,
        "t_plan": t_plan,
        "cpu_plan": cpu_plan,
        "gap_mm": sum(b - a for a, b in fp.heads.gaps),
        "validator_s": sum(v.value for v in violations if v.kind == "unsupported"),
        "recheck_s": RECHECK.unsupported_time(data),
        "reason": fp.reason,
    }


def _with_rule(doc: dict, rule: str) -> dict:
    doc["fixture"]["support_rule"] = rule
    return doc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=16)
    ap.add_argument("--count", type=int, default=32)
    ap.add_argument("--reverse", action="store_true", help="also plan each outline clockwise")
    ap.add_argument("--rule", choices=("seed", "centroid"), default="seed", help="the support rule")
    args = ap.parse_args()
    print(f"machine: {platform.machine()}; seed {args.seed}, {args.count} outlines, support rule {args.rule}")
    print(
        "| outline | plan | heads | heads/m | plan s | plan CPU s | no head within d_max mm | validator s | re-check s |"
        + (" heads cw |" if args.reverse else "")
    )
    print("|---|---|---|---|---|---|---|---|---|" + ("---|" if args.reverse else ""))
    rows = []
    for o in OUTLINES.outlines(args.seed, args.count):
        r = measure(_with_rule(o.workpiece(), args.rule))
        rows.append(r)
        back = f" {measure(_with_rule(o.workpiece(reverse=True), args.rule))['heads']} |" if args.reverse else ""
        print(
            f"| {r['name']} | {r['status']} | {r['heads']} | {r['per_m']:.2f} | {r['t_plan']:.1f} | {r['cpu_plan']:.2f} | "
            f"{r['gap_mm']:.1f} | {r['validator_s']:.2f} | {r['recheck_s']:.2f} |{back}",
            flush=True,
        )
    complete = sum(r["status"] == "complete" for r in rows)
    print(
        f"\ncomplete {complete} of {len(rows)}; planning time {sum(r['t_plan'] for r in rows):.0f} s in all, "
        f"longest {max(r['t_plan'] for r in rows):.1f} s; CPU {sum(r['cpu_plan'] for r in rows):.1f} s in all, "
        f"{min(r['cpu_plan'] for r in rows):.2f}–{max(r['cpu_plan'] for r in rows):.2f} s per outline"
    )


if __name__ == "__main__":
    main()
