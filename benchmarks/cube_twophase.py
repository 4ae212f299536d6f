"""Two-phase solvers side by side on the same seeded random states.

manipla (each table preset, in a fresh process each) and the `kociemba` package (C implementation of Kociemba's
algorithm, from PyPI) always run; Chen Shuang's min2phase (Java) and
efrantar's rob-twophase (C++) run too when a driver command is given in
MIN2PHASE_DRIVER / ROB_TWOPHASE_DRIVER (built by the user from their public
sources; nothing of theirs is in this repository). In the command, `{max}`
is replaced by the length target or `none`; the driver reads facelet
strings on stdin, one per line, and writes "<seconds> <length> <moves>" per
state, timing the solve alone.
Everything is single-threaded; every solution is checked.

    python benchmarks/cube_twophase.py [--states 200] [--rounds 1] [--targets 20,none] [--json]

Ratios are to rob-twophase when its driver is given, else to kociemba;
with several rounds, each solver's pooled times are summarised and the
ratio of its median to the reference's is also given per round.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable

from manipla.cube import Cube
from manipla.cube import tables as cube_tables

PRESETS = ("small", "fast")
KOCIEMBA = "kociemba (C, PyPI)"


def percentile(values: list[float], q: float) -> float:
    s = sorted(values)
    return s[min(len(s) - 1, int(round(q * (len(s) - 1))))]


def summarise(
    name: str, times: list[float], lengths: list[int], init_cold: float | None, init_cached: float | None
) -> dict:
    return {
        "solver": name,
        "init_cold_s": init_cold,
        "init_cached_s": init_cached,
        "median_ms": 1000 * statistics.median(times),
        "p90_ms": 1000 * percentile(times, 0.9),
        "max_ms": 1000 * max(times),
        "mean_len": statistics.mean(lengths),
        "max_len": max(lengths),
    }


def time_subprocess(code: str, env: dict[str, str] | None = None) -> float:
    """Wall time of a fresh interpreter running `code` (which prints its own seconds)."""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    return float(out.stdout.strip().splitlines()[-1])


def manipla_init(preset: str) -> tuple[float, float]:
    """Cold (empty cache: build every table) and cached start-up times."""
    code = (
        "import time; t = time.perf_counter(); from manipla.cube import tables, Cube, solve; "
        f"tables.load(progress=False, preset={preset!r}); solve(Cube.random(0), threads=1, preset={preset!r}); "
        "print(time.perf_counter() - t)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "MANIPLA_CACHE": tmp}
        cold = time_subprocess(code, env)
        cached = time_subprocess(code, env)
    return cold, cached


def run_manipla(states: list[Cube], max_length: int | None, preset: str) -> tuple[list[float], list[float], list[int]]:
    """Times around the Python call, the solver's own timer (as the C++ and Java drivers report
    theirs) and lengths. One fresh process per preset: a process serves `small` requests with
    `fast` tables once loaded."""
    code = (
        "import json, sys, time; from manipla.cube import Cube, solve, tables; "
        f"tables.load(progress=False, preset={preset!r}); rows = []\n"
        # Warm up as the reference drivers do: solves of other random states before the timed ones.
        "for i in range(50):\n"
        f"    solve(Cube.random(10**12 + i), max_length={max_length!r}, timeout=None, threads=1, progress=False, "
        f"preset={preset!r})\n"
        "for f in sys.stdin.read().split():\n"
        "    c = Cube.from_facelets(f); t0 = time.perf_counter()\n"
        f"    sol = solve(c, max_length={max_length!r}, timeout=None, threads=1, progress=False, preset={preset!r})\n"
        "    rows.append((time.perf_counter() - t0, sol.time_s, ' '.join(map(str, sol.moves))))\n"
        "print(json.dumps(rows))"
    )
    stdin = "".join(c.facelets + "\n" for c in states)
    out = subprocess.run([sys.executable, "-c", code], input=stdin, capture_output=True, text=True, check=True)
    times, own_times, lengths = [], [], []
    for c, (seconds, own_seconds, moves) in zip(states, json.loads(out.stdout), strict=True):
        assert c.apply(moves).is_solved, f"manipla failed on {c.facelets}"
        times.append(seconds)
        own_times.append(own_seconds)
        lengths.append(len(moves.split()))
    return times, own_times, lengths


def run_kociemba(states: list[Cube], max_length: int | None) -> tuple[list[float], list[int]]:
    import kociemba

    depth = 24 if max_length is None else max_length
    times, lengths = [], []
    for c in states:
        t0 = time.perf_counter()
        text = kociemba.solve(c.facelets, max_depth=depth)
        times.append(time.perf_counter() - t0)
        assert c.apply(text).is_solved, f"kociemba failed on {c.facelets}"
        lengths.append(len(text.split()))
    return times, lengths


def kociemba_init() -> float:
    return time_subprocess(
        "import time; t = time.perf_counter(); import kociemba; "
        "kociemba.solve('DRLUUBFBRBLURRLRUBLRDDFDLFUFUFFDBRDUBRUFLLFDDBFLUBLRBD'); print(time.perf_counter() - t)"
    )


def run_driver(command: str, states: list[Cube], max_length: int | None) -> tuple[list[float], list[int], float]:
    """Run an external driver; returns per-solve times, lengths and its wall time."""
    stdin = "".join(c.facelets + "\n" for c in states)
    command = command.replace("{max}", "none" if max_length is None else str(max_length))
    t0 = time.perf_counter()
    out = subprocess.run(shlex.split(command), input=stdin, capture_output=True, text=True, check=True).stdout
    wall = time.perf_counter() - t0
    times, lengths = [], []
    rows = [line.split(maxsplit=2) for line in out.splitlines() if line.strip() and not line.startswith("#")]
    for c, row in zip(states, rows, strict=True):
        moves = row[2] if len(row) > 2 else ""
        assert c.apply(moves).is_solved, f"{command} failed on {c.facelets}"
        times.append(float(row[0]))
        lengths.append(int(row[1]))
    return times, lengths, wall


def table(rows: list[dict], reference: dict) -> str:
    head = (
        "| solver | init cold (s) | init cached (s) | median (ms) | p90 (ms) | max (ms) | mean len | max len "
        "| median ratio | p90 ratio | median ratio by round |"
    )
    lines = [head, "|" + "---|" * 11]
    fmt = lambda x, spec: "–" if x is None else format(x, spec)
    for r in rows:
        lines.append(
            f"| {r['solver']} | {fmt(r['init_cold_s'], '.2f')} | {fmt(r['init_cached_s'], '.3f')} | {r['median_ms']:.3f} | "
            f"{r['p90_ms']:.3f} | {r['max_ms']:.1f} | {r['mean_len']:.2f} | {r['max_len']} | "
            f"{r['median_ms'] / reference['median_ms']:.4f} | {r['p90_ms'] / reference['p90_ms']:.4f} | "
            f"{r['round_median_ratio_min']:.2f}–{r['round_median_ratio_max']:.2f} |"
        )
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--states", type=int, default=200)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--targets", default="20,none", help="comma-separated length targets; 'none' = first solution")
    parser.add_argument("--rounds", type=int, default=1, help="rounds of fresh processes, the solvers' order rotated")
    parser.add_argument(
        "--kociemba-rounds",
        type=int,
        default=1,
        help="rounds that also run kociemba (0: none; it takes seconds to minutes on some states at 20 moves)",
    )
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    states = [Cube.random(args.first_seed + i) for i in range(args.states)]
    for preset in PRESETS:
        cube_tables.load(progress=False, preset=preset)
    init = {preset: manipla_init(preset) for preset in PRESETS}
    k_init = kociemba_init() if args.kociemba_rounds else None
    drivers = {"min2phase": os.environ.get("MIN2PHASE_DRIVER"), "rob-twophase": os.environ.get("ROB_TWOPHASE_DRIVER")}
    reference = "rob-twophase" if drivers["rob-twophase"] else KOCIEMBA

    # Each runner solves every state once and gives one or more rows: (times, lengths) by name.
    Rows = dict[str, tuple[list[float], list[int]]]

    def runners(target: int | None) -> dict[str, Callable[[], Rows]]:
        def manipla(preset: str) -> Rows:
            times, own_times, lengths = run_manipla(states, target, preset)
            return {f"manipla {preset}": (times, lengths), f"manipla {preset}, own timer": (own_times, lengths)}

        run: dict[str, Callable[[], Rows]] = {f"manipla {p}": (lambda p=p: manipla(p)) for p in PRESETS}
        run[KOCIEMBA] = lambda: {KOCIEMBA: run_kociemba(states, target)}
        for name, command in drivers.items():
            if command:
                run[name] = lambda name=name, c=command: {name: run_driver(c, states, target)[:2]}
        return run

    report: dict = {
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()}",
        "states": args.states,
        "rounds": args.rounds,
        "reference": reference,
        "results": {},
    }
    for target_text in args.targets.split(","):
        target = None if target_text == "none" else int(target_text)
        run = runners(target)
        order = list(run)
        times: dict[str, list[float]] = {}
        lengths: dict[str, list[int]] = {}
        round_medians: dict[str, list[float]] = {}
        for r in range(args.rounds):
            for runner in order[r % len(order) :] + order[: r % len(order)]:
                if runner == KOCIEMBA and r >= args.kociemba_rounds:
                    continue
                for name, (t, length) in run[runner]().items():
                    times.setdefault(name, []).extend(t)
                    lengths.setdefault(name, []).extend(length)
                    round_medians.setdefault(name, []).append(statistics.median(t))
        rows = []
        for name in sorted(times, key=lambda n: (order.index(n.removesuffix(", own timer")), n)):
            init_cold, init_cached = init.get(name.removeprefix("manipla "), (None, None))
            if name == KOCIEMBA:
                init_cached = k_init
            row = summarise(name, times[name], lengths[name], init_cold, init_cached)
            ratios = [a / b for a, b in zip(round_medians[name], round_medians[reference])]
            row["round_median_ratio_min"], row["round_median_ratio_max"] = min(ratios), max(ratios)
            rows.append(row)
        label = f"max_length={target}" if target is not None else "no length target (first solution)"
        report["results"][label] = rows
        if not args.json:
            print(
                f"\n{args.states} random states x {args.rounds} rounds, one thread, {label}; ratios are solver / {reference}\n"
            )
            print(table(rows, next(r for r in rows if r["solver"] == reference)))
    report["manipla_max_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"\nmachine: {report['machine']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
