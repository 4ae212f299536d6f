"""Localize on rendered cubes: sticker and state accuracy, pose error and time, against the ground truth.

    python benchmarks/rubik_vision.py [--cubes 200] [--first-seed 1] [--noise 6] [--looks 3] [--json FILE]

For each seeded random cube, the shipped cell is built with it and the six
vision cameras render it under each of the three lighting set-ups
(manipla.vision.LIGHTINGS) with Gaussian sensor noise; Localize reads the
frames and is compared with the simulation's ground truth (the cubies'
poses). Per lighting it prints: states accepted (status ok) and of those
read wrong (the figure that must stay 0), states flagged (low confidence,
invalid, not found) and of those whose reading was in fact right, sticker
accuracy over every reading, the worst accepted pose error, the smallest
margin of an accepted reading, and the median times to render and to
localize.
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict

import numpy as np

from manipla.cube import Cube
from manipla.rubik.cell import load_cell
from manipla.rubik.execute.world import CellWorld
from manipla.vision import LIGHTINGS, CubeGeometry, localize, pose_error, see


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cubes", type=int, default=200)
    parser.add_argument("--first-seed", type=int, default=1)
    parser.add_argument("--noise", type=float, default=6.0, help="sensor noise σ, grey levels")
    parser.add_argument("--looks", type=int, default=3, help="looks at most per recognition")
    parser.add_argument("--json", metavar="FILE", help="write every reading's figures here")
    args = parser.parse_args()
    cell = load_cell(None)
    geometry = CubeGeometry(cell.cube_size)
    rows = []
    for seed in range(args.first_seed, args.first_seed + args.cubes):
        world = CellWorld.build(cell, Cube.random(seed).facelets)
        truth, true_pose = world.read_cube().facelets, world.cube_pose()
        for name, lighting in LIGHTINGS.items():
            start = time.perf_counter()
            frames, result = see(
                world, looks=args.looks, lighting=lighting, noise=args.noise, rng=np.random.default_rng(seed)
            )
            seen = time.perf_counter()
            localize(frames, geometry)
            localized = time.perf_counter() - seen
            error = pose_error(result.pose, true_pose) if result.pose is not None else (None, None)
            right = sum(a == b for a, b in zip(result.facelets or "", truth))
            rows.append(
                {
                    "seed": seed,
                    "lighting": name,
                    "status": result.status.value,
                    "correct": result.facelets == truth,
                    "stickers_right": right,
                    "pose_mm": error[0],
                    "pose_deg": error[1],
                    "min_margin": min(result.confidence) if result.confidence else None,
                    "looks": result.looks,
                    "seconds": seen - start,
                    "localize_s": localized,
                }
            )
        print(
            f"cube {seed}: "
            + ", ".join(
                f"{r['lighting']} {r['status']}{' (read wrong)' if r['status'] == 'ok' and not r['correct'] else ''}"
                for r in rows[-len(LIGHTINGS) :]
            ),
            flush=True,
        )
    print()
    print(summary(rows))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


def summary(rows: list[dict]) -> str:
    by_lighting = defaultdict(list)
    for row in rows:
        by_lighting[row["lighting"]].append(row)
    lines = [
        f"{'lighting':<10} {'states':>6} {'accepted':>8} {'acc.wrong':>9} {'flagged':>7} {'fl.right':>8} "
        f"{'stickers':>8} {'pose mm':>7} {'pose °':>6} {'margin':>6} {'looks':>5} {'total s':>7} {'localize s':>10}"
    ]
    for name, group in [*by_lighting.items(), ("all", rows)]:
        accepted = [r for r in group if r["status"] == "ok"]
        flagged = [r for r in group if r["status"] != "ok"]
        stickers = sum(r["stickers_right"] for r in group) / (54 * len(group))
        mm = max((r["pose_mm"] for r in accepted), default=float("nan"))
        deg = max((r["pose_deg"] for r in accepted), default=float("nan"))
        margin = min((r["min_margin"] for r in accepted), default=float("nan"))
        lines.append(
            f"{name:<10} {len(group):>6} {len(accepted):>8} {sum(not r['correct'] for r in accepted):>9} "
            f"{len(flagged):>7} {sum(r['correct'] for r in flagged):>8} {100 * stickers:>7.2f}% "
            f"{mm:>7.2f} {deg:>6.2f} {margin:>6.1f} {np.mean([r['looks'] for r in group]):>5.2f} "
            f"{np.median([r['seconds'] for r in group]):>7.2f} "
            f"{np.median([r['localize_s'] for r in group]):>10.3f}"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    main()
