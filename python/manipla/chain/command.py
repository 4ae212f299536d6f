"""`manipla chain plan SCENE`: plan, check, time-scale, report, draw."""

from __future__ import annotations

import argparse
import json
import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..core.outputs import check_writable

TRAJECTORY_FORMAT = "manipla.chain.trajectory/1"


def add_parser(sub) -> None:
    p = sub.add_parser("plan", help="plan a closed-chain path for a scene file (YAML/JSON)")
    p.add_argument("scene", help="scene file, e.g. examples/chain/beam_over_box.yaml")
    p.add_argument("--intervals", type=int, default=None, help="B-spline intervals N (default: the scene's, else 25)")
    p.add_argument("--margin", type=float, default=None, help="clearance margin in metres (default 0.005)")
    p.add_argument(
        "--compiled",
        action="store_true",
        help="compile the NLP functions to C (8–30 s once per scene shape, then cached; ~3x faster)",
    )
    p.add_argument("--plot", metavar="FILE", help="write a picture of the plan (PNG or SVG)")
    p.add_argument("--trajectory", metavar="FILE", help="time-scale the path and write q(t) samples as JSON")
    p.add_argument(
        "--samples",
        type=int,
        default=501,
        metavar="N",
        help="with --trajectory: how many evenly timed samples (default 501)",
    )
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_plan)


def cmd_plan(args: argparse.Namespace) -> int:
    # Imported here so that `manipla cube …` does not load CasADi and Pinocchio.
    from .checker import PathChecker
    from .metrics import path_metrics
    from .planner import plan_closed_chain
    from .scene import load_scene

    problem, options, data = load_scene(args.scene)
    if args.intervals is not None:
        if not 2 <= args.intervals <= 400:
            raise ValueError(f"--intervals must be between 2 and 400, got {args.intervals}")
        options = replace(options, intervals=args.intervals)
    if args.margin is not None:
        if not np.isfinite(args.margin) or args.margin < 0:
            raise ValueError(f"--margin must be a non-negative number, got {args.margin}")
        options = replace(options, margin=args.margin)
    if args.compiled:
        options = replace(options, compiled=True)
    if not 2 <= args.samples <= 100_000:
        raise ValueError(f"--samples must be between 2 and 100000, got {args.samples}")
    for flag, path in (("--plot", args.plot), ("--trajectory", args.trajectory)):
        check_writable(flag, path)
    result = plan_closed_chain(problem, options)
    out = {"scene": data.get("name", args.scene), **result.to_dict()}
    lines = [
        f"{out['scene']}: {result.status}" + (f" — {result.reason}" if result.reason else ""),
        f"  IPOPT {result.stats.ipopt_status or '-'}, {result.stats.iterations} iterations, "
        f"{result.stats.cpu_time:.3f} s CPU, of which {result.stats.setup_time:.3f} s set-up "
        f"({result.stats.solver}); initial path: {result.stats.initial_path or '-'}",
        f"  closure residual: knots {result.stats.knot_residual:.1e}, spline between knots "
        f"{result.stats.spline_residual:.1e}, executed {result.stats.dense_residual:.1e} "
        f"(projection moved joints by ≤ {result.stats.max_correction:.1e} rad)",
        f"  smallest clearance {result.stats.min_clearance * 1000:.1f} mm",
    ]
    if result.path is not None and result.success:
        s = np.linspace(0.0, 1.0, 1000)
        Q = result.path(s)
        checker = PathChecker(problem.mechanism)
        metrics = path_metrics(checker, Q, problem.desired_pose, problem.weights)
        out["metrics"] = metrics
        lines.append(
            "  independent check (Pinocchio + coal, 1000 samples): "
            + ", ".join(f"{k} {v:.3g}" for k, v in metrics.items())
        )
        if args.trajectory:
            from .timing import time_scale

            trajectory = time_scale(result.path)
            t = np.linspace(0.0, trajectory.duration, args.samples)
            Qt, V, A = trajectory.sample(t)
            with open(args.trajectory, "w") as f:
                # the scene rides along, and where it is from the trajectory file (robot files are named
                # relative to it), so the file is enough to show the motion (manipla view)
                where = os.path.relpath(Path(args.scene).resolve(), Path(args.trajectory).resolve().parent)
                json.dump(
                    {
                        "format": TRAJECTORY_FORMAT,
                        "scene": data,
                        "scene_file": where,
                        "duration": trajectory.duration,
                        "t": t.tolist(),
                        "q": Qt.tolist(),
                        "qd": V.tolist(),
                        "qdd": A.tolist(),
                        "joints": [n for a in problem.mechanism.arms for n in a.robot.joint_names],
                    },
                    f,
                )
            out["duration"] = trajectory.duration
            lines.append(f"  time-scaled: {trajectory.duration:.2f} s under the joint limits → {args.trajectory}")
    if args.plot and result.path is not None:
        from .plot import plot_plan

        plot_plan(problem, result, args.plot, title=f"{out['scene']}: {result.status}")
        lines.append(f"  picture → {args.plot}")
    print(json.dumps(_json_safe(out), indent=2, allow_nan=False) if args.json else "\n".join(lines))
    return 0 if result.success else 1


def _json_safe(value):
    """NaN and infinity (a figure no NLP produced) as null: JSON has no such numbers."""
    if isinstance(value, float) and not np.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value
