"""Optimal solving: time to prove optimality, by optimal depth.

States of known optimal depth are found from seeded random scrambles (a
two-phase search shows the depth is at most D, the optimal search proves it
is exactly D); random states are drawn uniformly. Tomas Rokicki's nxopt runs
on the same states when NXOPT_DRIVER names a driver command (built by the
user from its public source; nothing of it is in this repository): it reads
one scramble per line on stdin and writes "<seconds> <length> <moves>".

    python benchmarks/cube_optimal.py [--preset small|large] [--depths 14,16] [--per-depth 5] [--random 3] [--threads 2]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shlex
import statistics
import subprocess
import sys
import time

from manipla.cube import Cube, moves, solve
from manipla.cube import tables as cube_tables


def scramble(seed: int, length: int) -> str:
    """A seeded random canonical move sequence."""
    import random

    rng = random.Random(seed)
    out: list[str] = []
    while len(out) < length:
        m = rng.choice("URFDLB") + rng.choice(["", "2", "'"])
        if out and (out[-1][0] == m[0] or "URFDLB".index(out[-1][0]) == "URFDLB".index(m[0]) + 3):
            continue
        out.append(m)
    return " ".join(out)


def states_of_depth(depth: int, count: int, threads: int, timeout: float, preset: str) -> list[tuple[str, dict]]:
    found: list[tuple[str, dict]] = []
    seed = 1000 * depth
    while len(found) < count:
        seed += 1
        text = scramble(seed, depth + 3)
        cube = Cube.from_moves(text)
        quick = solve(cube, max_length=depth, timeout=0.5, threads=threads, progress=False)
        if not quick.target_met:
            continue
        sol = solve(cube, optimal=True, timeout=timeout, threads=threads, progress=False, preset=preset)
        if sol.optimal and sol.length == depth:
            found.append((text, {"time_s": sol.time_s, "nodes": sol.nodes, "length": sol.length}))
    return found


def random_states(count: int, threads: int, timeout: float, preset: str) -> list[tuple[str, dict]]:
    out = []
    for seed in range(count):
        cube = Cube.random(seed)
        text = " ".join(moves.invert(solve(cube, max_length=20, timeout=None, threads=threads, progress=False).moves))
        sol = solve(cube, optimal=True, timeout=timeout, threads=threads, progress=False, preset=preset)
        out.append((text, {"time_s": sol.time_s, "nodes": sol.nodes, "length": sol.length, "optimal": sol.optimal}))
    return out


def run_nxopt(command: str, scrambles: list[str]) -> list[float]:
    out = subprocess.run(
        shlex.split(command), input="".join(s + "\n" for s in scrambles), capture_output=True, text=True, check=True
    ).stdout
    rows = [line.split(maxsplit=2) for line in out.splitlines() if line.strip() and not line.startswith("#")]
    times = []
    for text, row in zip(scrambles, rows, strict=True):
        assert Cube.from_moves(text).apply(row[2] if len(row) > 2 else "").is_solved, f"nxopt failed on {text}"
        times.append(float(row[0]))
    return times


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--preset", choices=["small", "large"], default="small")
    parser.add_argument("--depths", default="14,16")
    parser.add_argument("--per-depth", type=int, default=5)
    parser.add_argument("--random", type=int, default=3, help="random states (optimal depth 17-19 mostly)")
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--timeout", type=float, default=1800.0, help="seconds per state")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    t0 = time.perf_counter()
    folder = cube_tables.load(progress=False, optimal=True, preset=args.preset)
    load_s = time.perf_counter() - t0
    files = {f.name: f.size_bytes for f in cube_tables.table_files(folder)}
    used = ("phase1_prune", "corners_pdb") if args.preset == "small" else ("corners_pdb", "optimal_large_prune")
    optimal_bytes = sum(files[n] for n in used)

    groups: dict[str, list[tuple[str, dict]]] = {}
    for d in (int(x) for x in args.depths.split(",") if x):
        groups[f"depth {d}"] = states_of_depth(d, args.per_depth, args.threads, args.timeout, args.preset)
    if args.random:
        groups["random states"] = random_states(args.random, args.threads, args.timeout, args.preset)

    nxopt = os.environ.get("NXOPT_DRIVER")
    rows = []
    for name, items in groups.items():
        times = [r["time_s"] for _, r in items]
        row = {
            "states": name,
            "n": len(items),
            "lengths": sorted({r["length"] for _, r in items}),
            "proven": sum(r.get("optimal", True) for _, r in items),
            "median_s": statistics.median(times),
            "p90_s": sorted(times)[math.ceil(0.9 * len(times)) - 1],  # nearest rank
            "max_s": max(times),
            "median_nodes": statistics.median(r["nodes"] for _, r in items),
        }
        if nxopt:
            nx = run_nxopt(nxopt, [t for t, _ in items])
            row["nxopt_median_s"] = statistics.median(nx)
            row["ratio"] = row["median_s"] / row["nxopt_median_s"]
        rows.append(row)

    report = {
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        "threads": args.threads,
        "preset": args.preset,
        "table_bytes": optimal_bytes,
        "load_s": load_s,
        "rows": rows,
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(
        f"optimal solver, preset {args.preset} ({optimal_bytes / 2**20:.0f} MiB of tables, loaded in {load_s:.2f} s), {args.threads} threads\n"
    )
    head = "| states | n | optimal lengths | proven | median (s) | p90 (s) | max (s) | median nodes |" + (
        " nxopt median (s) | ratio |" if nxopt else ""
    )
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for r in rows:
        line = (
            f"| {r['states']} | {r['n']} | {','.join(map(str, r['lengths']))} | {r['proven']}/{r['n']} | {r['median_s']:.3f} | "
            f"{r['p90_s']:.3f} | {r['max_s']:.3f} | {r['median_nodes']:.3g} |"
        )
        if nxopt:
            line += f" {r['nxopt_median_s']:.3f} | {r['ratio']:.2f} |"
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
