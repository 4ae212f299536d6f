"""`manipla rubik see`: build the simulated cell with a cube, look at it, and read it."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

FACES = "URFDLB"


def add_parser(sub) -> None:
    p = sub.add_parser("see", help="read a simulated cube from the vision cameras (OpenCV)")
    source = p.add_mutually_exclusive_group()
    source.add_argument("--random", metavar="SEED", type=int, help="a uniformly random cube from this seed")
    source.add_argument("--scramble", metavar="MOVES", help="scramble from solved, e.g. \"R U R' U'\"")
    p.add_argument("--lighting", default="bright", help="bright, dim or warm_side (default bright)")
    p.add_argument("--noise", type=float, default=4.0, metavar="SIGMA", help="sensor noise, grey levels (default 4)")
    p.add_argument("--save", metavar="DIR", help="write each view (PNG) with the stickers read drawn")
    p.add_argument("--json", action="store_true", help="one JSON object: the result and the ground truth")
    p.set_defaults(func=cmd_see)


def _facelets(args: argparse.Namespace) -> str:
    """The cube to build, from the arguments; errors name the argument."""
    from manipla.cube import Cube, CubeError

    try:
        if args.random is not None:
            return Cube.random(args.random).facelets
        return Cube.from_moves(args.scramble or "").facelets
    except (CubeError, ValueError) as exc:
        raise ValueError(f"{'random' if args.random is not None else 'scramble'}: {exc}") from None


def _options(args: argparse.Namespace):
    from .lighting import LIGHTINGS

    if args.lighting not in LIGHTINGS:
        raise ValueError(f"lighting: {args.lighting!r} is not one of {', '.join(LIGHTINGS)}")
    if not 0 <= args.noise <= 100:
        raise ValueError(f"noise: {args.noise} is not between 0 and 100 grey levels")
    return LIGHTINGS[args.lighting], args.noise


def cmd_see(args: argparse.Namespace) -> int:
    from manipla.rubik.cell import load_cell
    from manipla.rubik.execute.world import CellWorld

    from .draw import annotated
    from .geometry import CubeGeometry
    from .look import see
    from .pose import pose_error

    facelets = _facelets(args)
    lighting, noise = _options(args)
    cell = load_cell(None)
    world = CellWorld.build(cell, facelets)
    start = time.perf_counter()
    frames, result = see(world, lighting=lighting, noise=noise)
    seconds = time.perf_counter() - start
    truth = world.read_cube().facelets
    error = pose_error(result.pose, world.cube_pose()) if result.pose is not None else None
    if args.save:
        folder = Path(args.save)
        folder.mkdir(parents=True, exist_ok=True)
        import cv2

        for view, picture in annotated(frames, result, CubeGeometry(cell.cube_size)).items():
            cv2.imwrite(str(folder / f"view_{view}.png"), picture)
    report = result.to_dict() | {
        "lighting": lighting.name,
        "noise": noise,
        "seconds": round(seconds, 3),
        "ground_truth": truth,
        "matches_ground_truth": result.facelets == truth,
        "pose_error_mm": None if error is None else round(error[0], 3),
        "pose_error_deg": None if error is None else round(error[1], 3),
    }
    print(json.dumps(report, indent=2) if args.json else _text(report))
    return 0 if result.accepted and result.facelets == truth else 1


def _text(report: dict) -> str:
    lines = [f"status: {report['status']}" + (f" — {report['reason']}" if report["reason"] else "")]
    if report["facelets"]:
        lines += ["", *_net(report["facelets"], report["confidence"], set(report["doubtful"])), ""]
        lines.append(f"matches the simulation's ground truth: {'yes' if report['matches_ground_truth'] else 'no'}")
    if report["pose_error_mm"] is not None:
        lines.append(f"pose error: {report['pose_error_mm']:.2f} mm, {report['pose_error_deg']:.2f}°")
    lines.append(
        f"{report['seconds']:.2f} s, {report['looks']} look(s) ({report['lighting']} light, "
        f"noise σ {report['noise']:g})"
    )
    return "\n".join(lines)


def _net(facelets: str, confidence: list[float], doubtful: set[int]) -> list[str]:
    """The net, each sticker as its letter and margin (ΔE), doubtful ones marked '?'."""

    def cell(i: int) -> str:
        return f"{facelets[i]}{min(confidence[i], 99):3.0f}{'?' if i in doubtful else ' '}"

    def row(face: str, r: int) -> str:
        return " ".join(cell(9 * FACES.index(face) + 3 * r + k) for k in range(3))

    blank = " " * len(row("U", 0))
    lines = []
    for band in ("U", "LFRB", "D"):
        for r in range(3):
            lines.append(f"{blank}  {row(band, r)}" if len(band) == 1 else "  ".join(row(f, r) for f in band))
    return lines
