"""`manipla rubik plan|show|check|run|grasps|see`: plan a dual-arm solve, read it, re-check it, execute it,
read a cube from the cameras (`manipla.vision.command`)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("plan", help="plan the dual-arm solution of a cube (skills, grasps, paths)")
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument("--facelets", metavar="S", help="54-character facelet string (URFDLB order)")
    source.add_argument("--scramble", metavar="MOVES", help="scramble from solved, e.g. \"R U R' U'\"")
    source.add_argument("--random", metavar="SEED", type=int, help="a uniformly random cube from this seed")
    p.add_argument("-o", "--output", metavar="FILE", help="write the plan (JSON)")
    p.add_argument("--cell", metavar="FILE", help="cell file (YAML/JSON; default: the shipped IRp-6 cell)")
    p.add_argument(
        "--policy",
        choices=("execution-aware", "fixed"),
        default="execution-aware",
        help="execution-aware choice among many solutions (default), or the fixed baseline",
    )
    p.add_argument(
        "--solver-time", type=float, default=1.0, metavar="S", help="seconds for the two-phase solution search"
    )
    p.add_argument(
        "--optimal-time",
        type=float,
        default=1.0,
        metavar="S",
        help="seconds for the optimal search first (its solutions join the candidates when it "
        "proves the optimum in time; 0: no optimal search; default 1)",
    )
    p.add_argument("--timeline", metavar="FILE", help="write the timeline picture (SVG)")
    p.add_argument(
        "--check",
        action="store_true",
        help="re-check the plan independently before reporting (as 'manipla rubik check': all layers, "
        "the dense one with a progress bar); the exit status is 1 if it finds anything",
    )
    p.add_argument("--json", action="store_true", help="machine-readable summary")
    p.set_defaults(func=cmd_plan)

    s = sub.add_parser("show", help="print a plan's timeline and draw it")
    s.add_argument("plan", help="plan file written by 'manipla rubik plan -o'")
    s.add_argument("--svg", metavar="FILE", help="write the timeline picture (SVG)")
    s.add_argument("--steps", type=int, default=None, metavar="N", help="print only the first N steps")
    s.add_argument("--gif", metavar="FILE", help="write an animation of the plan (GIF)")
    s.add_argument(
        "--window",
        type=float,
        nargs=2,
        default=None,
        metavar=("FROM", "TO"),
        help="seconds of the plan the animation shows (default: the whole plan)",
    )
    s.add_argument(
        "--speed",
        type=float,
        default=None,
        metavar="X",
        help="the animation runs X times faster than the plan (default: the shown stretch in about "
        "30 s, at least real time)",
    )
    s.add_argument("--picture", metavar="FILE", help="write snapshots of the cell at four moments (PNG)")
    s.add_argument("--json", action="store_true", help="machine-readable summary")
    s.set_defaults(func=cmd_show)

    c = sub.add_parser(
        "check",
        help="re-check a plan independently: symbolic replay, timing rules, a sticker "
        "geometry replay (MuJoCo kinematics), dense collision check (Pinocchio + coal)",
    )
    c.add_argument("plan", help="plan file")
    c.add_argument("--cell", metavar="FILE", help="cell file (default: the one the plan names, else the shipped one)")
    c.add_argument("--resolution", type=float, default=0.02, metavar="RAD", help="largest joint step between samples")
    c.add_argument("--no-dense", action="store_true", help="leave out the dense collision check (the slow layer)")
    c.add_argument("--json", action="store_true", help="machine-readable report")
    c.set_defaults(func=cmd_check)

    r = sub.add_parser(
        "run",
        help="execute a plan in the simulated cell (MuJoCo) through the agents",
        description="Put a cube in the simulated cell, find it and read it with the cameras "
        "(Localize), plan from what they saw, and execute the plan through the agents. "
        "With --plan, execute a plan file; its Localize step checks the cube is as planned.",
    )
    source = r.add_mutually_exclusive_group(required=True)
    source.add_argument("--plan", metavar="FILE", help="a plan file written by 'manipla rubik plan -o'")
    source.add_argument("--facelets", metavar="S", help="put this cube in the cell (54 facelets)")
    source.add_argument("--scramble", metavar="MOVES", help="put this scramble in the cell")
    source.add_argument("--random", metavar="SEED", type=int, help="put a random cube in the cell")
    r.add_argument(
        "--no-localize",
        action="store_true",
        help="plan from the given state and the cell file's stand instead of from the cameras",
    )
    r.add_argument(
        "--cube-offset-mm",
        type=float,
        nargs=2,
        default=(0.0, 0.0),
        metavar=("DX", "DY"),
        help="put the simulated cube this far (mm, world x y) from where it is expected: the cell's "
        "stand, or the plan's place for it with --plan (default 0 0)",
    )
    r.add_argument(
        "--replans",
        type=int,
        default=2,
        metavar="N",
        help="plans made again when Localize finds the cube not as planned (moved, or turned) before "
        "an arm has moved (default 2; 0: stop at once)",
    )
    r.add_argument("--lighting", default="bright", help="the cameras' lighting: bright, dim or warm_side")
    r.add_argument("--noise", type=float, default=4.0, metavar="SIGMA", help="camera noise, grey levels (default 4)")
    r.add_argument("--cell", metavar="FILE", help="cell file (default: the plan's, else the shipped one)")
    r.add_argument("--solver-time", type=float, default=1.0, metavar="S", help="seconds for the solution search")
    r.add_argument("--video", metavar="FILE", help="record the run from the offscreen renderer (.mp4 or .gif)")
    r.add_argument(
        "--transport",
        choices=("in-process", "zenoh"),
        default="in-process",
        help="in-process (lock-stepped, repeatable; default) or zenoh: each arm's ECP in a process "
        "of its own, over Zenoh on loopback",
    )
    r.add_argument(
        "--time-scale",
        type=float,
        default=0.5,
        metavar="S",
        help="with --transport zenoh: the agents' clock runs at S times the wall clock, 0 < S <= 1 "
        "(default 0.5: the simulation need not keep real time)",
    )
    r.add_argument(
        "--log-dir",
        metavar="DIR",
        default="rubik-run-logs",
        help="with --transport zenoh: where the processes' logs go (default: rubik-run-logs)",
    )
    r.add_argument("--json", action="store_true", help="one JSON object: steps, final_facelets, solved")
    r.set_defaults(func=cmd_run)

    g = sub.add_parser("grasps", help="draw the 48 grasp configurations (SVG)")
    g.add_argument("-o", "--output", metavar="FILE", required=True, help="SVG file")
    g.set_defaults(func=cmd_grasps)

    from manipla.vision.command import add_parser as add_see

    add_see(sub)


def _cube(args):
    from manipla.cube import Cube

    if args.facelets is not None:
        return Cube.from_facelets(args.facelets)
    if args.scramble is not None:
        return Cube.from_moves(args.scramble)
    return Cube.random(args.random)


def cmd_plan(args: argparse.Namespace) -> int:
    from manipla.cube import tables

    from .cell import load_cell
    from .planfile import plan_to_dict, write_plan
    from .planner import RubikOptions, plan_rubik
    from .show import timeline_svg

    cube = _cube(args)
    if not args.solver_time > 0:
        raise ValueError(f"--solver-time must be > 0, got {args.solver_time}")
    if not args.optimal_time >= 0:
        raise ValueError(f"--optimal-time must be ≥ 0, got {args.optimal_time}")
    cell = load_cell(args.cell)
    tables.load(progress=not args.json)
    options = RubikOptions(policy=args.policy, solver_time=args.solver_time, optimal_time=args.optimal_time)
    plan = plan_rubik(cube, cell, options, progress=not args.json and sys.stderr.isatty())
    data = plan_to_dict(plan, str(Path(args.cell).resolve()) if args.cell else None)
    if args.output:
        write_plan(plan, args.output, data["cell_file"])
    if args.timeline:
        Path(args.timeline).write_text(timeline_svg(data, [a.name for a in cell.arms]))
    summary = _summary(data)
    report = _checked(data, cell, bar=not args.json and sys.stderr.isatty()) if args.check and plan.ok else None
    if report is not None:
        summary["check"] = report.to_dict()
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(_summary_text(summary, args.output))
        if report is not None:
            print(_check_text("the plan", report))
    return 0 if plan.ok and (report is None or report.ok) else 1


def _checked(data: dict, cell, bar: bool):
    """The independent check of a plan, with a progress bar over its dense layer when `bar`."""
    from .check import check_plan

    if not bar:
        return check_plan(data, cell)
    from tqdm import tqdm

    with tqdm(total=len(data["steps"]), desc="checking (dense)", unit=" steps", file=sys.stderr) as shown:
        return check_plan(data, cell, progress=lambda done, total: shown.update(done - shown.n))


def _summary(data: dict) -> dict:
    skills: dict[str, int] = {}
    for s in data["steps"]:
        skills[s["skill"]] = skills.get(s["skill"], 0) + 1
    return {k: data[k] for k in ("status", "reason", "cell", "facelets", "estimates", "duration")} | {
        "skills": skills,
        "steps": len(data["steps"]),
        "planning_seconds": data["stats"].get("seconds", {}),
        "motions": data["stats"].get("motions", {}),
        "candidates": data["stats"].get("candidates"),
        "optimal_search": data["stats"].get("optimal"),
    }


def _shortest_label(s: dict) -> str:
    """What the shortest candidate is known to be: the proven optimum, or only the shortest
    the searches found in their time (with the proven lower bound)."""
    found, shortest = s.get("optimal_search"), s["estimates"].get("shortest")
    if found and found["status"] == "optimal" and shortest:
        if shortest["length"] == found["length"]:
            return "shortest (proven optimal)"
        return f"shortest executable (opt. {found['length']})"
    if found:
        return "shortest found, not proven"  # the line below gives the bound
    return "shortest candidate"


def _choice_text(s: dict) -> list[str]:
    """Why the chosen solution is longer than the shortest, when it is."""
    chosen, shortest = s["estimates"].get("chosen"), s["estimates"].get("shortest")
    found = s.get("optimal_search")
    lines = []
    if found and found["status"] != "optimal":
        lines.append(
            f"  the optimum was not proven in {found['budget_s']:g} s: no solution is shorter than "
            f"{found['lower_bound']} moves"
        )
    if chosen and shortest and chosen["length"] > shortest["length"]:
        lines.append(
            f"  chosen is {chosen['length'] - shortest['length']} move(s) longer than the shortest and "
            f"~{shortest['seconds'] - chosen['seconds']:.0f} s faster to execute (estimated)"
        )
    return lines


def _summary_text(s: dict, output: str | None) -> str:
    lines = [f"{s['cell']}: {s['status']}" + (f" — {s['reason']}" if s["reason"] else "")]
    for key, label in (
        ("chosen", "chosen (execution-aware)"),
        ("shortest", _shortest_label(s)),
        ("fixed_policy", "first solution, fixed policy"),
    ):
        e = s["estimates"].get(key)
        if e:
            lines.append(
                f"  {label:<30} {e['length']:2d} moves, {e['regrasps']:2d} regrasps, "
                f"~{e['seconds']:.0f} s: {e['moves']}"
            )
    lines += _choice_text(s)
    if s.get("candidates"):
        lines.append(f"  candidates timed by the DP: {s['candidates']}")
    if s["status"] in ("success", "solved_already"):
        lines.append(
            f"  plan: {s['steps']} skill steps ({', '.join(f'{k} {v}' for k, v in s['skills'].items())}), "
            f"{s['duration']:.1f} s of robot time"
        )
    t = s["planning_seconds"]
    if t:
        lines.append("  planning: " + ", ".join(f"{k} {v:.2f} s" for k, v in t.items()))
    m = s["motions"]
    if m:
        lines.append(
            f"  motions: {m.get('straight', 0)} straight, {m.get('via_home', 0)} through home, "
            f"{m.get('planned', 0)} planned by RRTConnect"
        )
    if output:
        lines.append(f"  plan → {output}  (manipla rubik show {output}; manipla rubik check {output})")
    return "\n".join(lines)


def cmd_show(args: argparse.Namespace) -> int:
    from .cell import load_cell
    from .planfile import read_plan
    from .show import timeline_svg, timeline_text

    data = read_plan(args.plan)
    if args.steps is not None and args.steps < 0:
        raise ValueError(f"--steps must be ≥ 0, got {args.steps}")
    arms = [a.name for a in load_cell(data.get("cell_file")).arms] if data.get("cell_file") else ["left", "right"]
    if args.svg:
        Path(args.svg).write_text(timeline_svg(data, arms))
    if args.gif or args.picture:
        _pictures(args, data)
    if args.json:
        print(json.dumps(_summary(data), indent=2))
    else:
        print(_summary_text(_summary(data), None))
        print(timeline_text(data, arms, args.steps))
        for name in ("svg", "gif", "picture"):
            if getattr(args, name):
                info = getattr(args, f"{name}_info", "")
                print(f"{name} → {getattr(args, name)}" + (f" ({info})" if info else ""))
    return 0


def _pictures(args, data: dict) -> None:
    from .cell import load_cell
    from .draw import GIF_FPS, default_speed, draw_animation, draw_moments

    if data["status"] != "success":
        raise ValueError(f"the plan's status is {data['status']}: nothing to draw")
    duration = max(s["start"] + s["duration"] for s in data["steps"])
    start, end = args.window or (0.0, duration)
    if not 0 <= start < end:
        raise ValueError(f"--window needs 0 ≤ FROM < TO, got {start} {end}")
    end = min(end, duration)
    speed = default_speed(end - start) if args.speed is None else args.speed
    if not 0 < speed <= 1000:
        raise ValueError(f"--speed must be in (0, 1000], got {speed}")
    cell = load_cell(data.get("cell_file"))
    if args.gif:
        frames = draw_animation(data, cell, args.gif, start, end, speed)
        args.gif_info = f"{start:.1f}–{end:.1f} s of the plan at ×{speed:g}: {frames} frames, {frames / GIF_FPS:.1f} s"
    if args.picture:
        draw_moments(data, cell, args.picture)


def cmd_check(args: argparse.Namespace) -> int:
    from .cell import load_cell
    from .check import check_plan
    from .planfile import read_plan

    if not 0 < args.resolution <= 0.2:
        raise ValueError(f"--resolution must be in (0, 0.2] rad, got {args.resolution}")
    data = read_plan(args.plan)
    cell = load_cell(args.cell or data.get("cell_file"))
    report = check_plan(data, cell, args.resolution, dense=not args.no_dense)
    if args.json:
        print(json.dumps(report.to_dict(), indent=2))
    else:
        print(_check_text(args.plan, report))
    return 0 if report.ok else 1


def _check_text(name: str, report) -> str:
    lines = [
        f"{name}: {'valid' if report.ok else 'INVALID'} — solved (geometry): {report.solved}, "
        f"solved (symbolic): {report.symbolic_solved}"
    ]
    lines += [f"  {layer}: {verdict}" for layer, verdict in report.layers.items()]
    if report.layers.get("dense") != "skipped (not asked for)":
        lines.append(
            f"  dense: {report.samples} samples, smallest clearance {report.min_clearance * 1000:.1f} mm, "
            f"turns closed to {report.max_turn_closure:.1e}"
        )
    lines += [f"  {v}" for v in report.violations] + [f"  note: {n}" for n in report.notes]
    return "\n".join(lines)


def cmd_run(args: argparse.Namespace) -> int:
    from .cell import load_cell
    from .execute.run import VisionSettings
    from .planfile import read_plan

    if args.video is not None:
        from ..sim.video import check_video_path

        check_video_path(args.video)
    if args.transport == "zenoh" and args.video is not None:
        raise ValueError("--video: a run over Zenoh is not recorded; record an in-process run")
    if not 0 < args.time_scale <= 1:
        raise ValueError(f"--time-scale: must be in (0, 1], got {args.time_scale}")
    if not args.solver_time > 0:
        raise ValueError(f"--solver-time must be > 0, got {args.solver_time}")
    if not all(abs(v) <= 50 for v in args.cube_offset_mm):
        raise ValueError(
            f"--cube-offset-mm: each within ±50 mm (the cube must stay on the stand), got {list(args.cube_offset_mm)}"
        )
    if not 0 <= args.replans <= 10:
        raise ValueError(f"--replans: must be 0 to 10, got {args.replans}")
    vision = VisionSettings(args.lighting, args.noise)
    offset = [v / 1000 for v in args.cube_offset_mm]
    if args.plan is not None:
        data = read_plan(args.plan)
        if data["status"] not in ("success", "solved_already"):
            raise ValueError(
                f"plan: status {data['status']} ({data.get('reason') or 'no reason given'}): nothing to run"
            )
        cell = load_cell(args.cell or data.get("cell_file"))
        return _execute(args, data, cell, _world(cell, data["facelets"], data, offset), vision, None)
    cell = load_cell(args.cell)
    world = _world(cell, _cube(args).facelets, None, offset)
    seen = None
    if not args.no_localize:
        _, seen = vision.look(world)
        if not seen.accepted:
            return _not_localized(args, seen, world)
    data = _plan_for(args, cell, seen, world)
    if data["status"] not in ("success", "solved_already"):
        raise ValueError(f"plan: status {data['status']} ({data.get('reason') or 'no reason given'}): nothing to run")
    return _execute(args, data, cell, world, vision, seen)


def _world(cell, facelets: str, plan: dict | None, offset):
    """The simulated cell with the cube `offset` (m) from where it is expected (the plan's place, else the stand)."""
    from .execute.run import planned_offset
    from .execute.world import CellWorld

    base = planned_offset(plan, cell) if plan is not None else (0.0, 0.0)
    return CellWorld.build(cell, facelets, cube_offset=(base[0] + offset[0], base[1] + offset[1]))


def _plan_for(args, cell, seen, world) -> dict:
    """Plan for the cube the cameras saw, where they saw it (or, with --no-localize, the given one at the stand)."""
    from manipla.cube import tables

    from .execute.replan import plan_for_seen
    from .planfile import plan_to_dict
    from .planner import RubikOptions, plan_rubik

    tables.load(progress=not args.json)
    options, cell_file = (
        RubikOptions(solver_time=args.solver_time),
        str(Path(args.cell).resolve()) if args.cell else None,
    )
    progress = not args.json and sys.stderr.isatty()
    if seen is not None:
        return plan_for_seen(seen, cell, options, cell_file, progress)
    return plan_to_dict(plan_rubik(_cube(args), cell, options, progress=progress), cell_file)


def _not_localized(args, seen, world) -> int:
    """The cameras could not read the cube with confidence: nothing is planned or moved."""
    report = {
        "status": "not_localized",
        "reason": f"Localize: {seen.status.value}: {seen.reason}",
        "solved": False,
        "seen_facelets": seen.facelets,
        "localize": seen.to_dict(),
        "final_facelets": world.read_cube().facelets,
        "steps": [],
    }
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"not localized: {report['reason']} after {seen.looks} look(s); nothing was planned or moved")
    return 1


def _execute(args, data: dict, cell, world, vision, seen) -> int:
    """Run the plan (and the plans made again when the cube is not as planned at Localize); report the last run."""
    from .execute.replan import run_replanning
    from .execute.run import execute
    from .planner import RubikOptions

    recorder = _recorder(args.video, world, cell) if args.video is not None else None

    def run(plan: dict):
        def progress(now: float, group: int) -> None:
            if not args.json and sys.stderr.isatty():
                print(
                    f"\r  simulated {now:5.1f} s of {plan['duration']:.1f} s planned",
                    end="",
                    file=sys.stderr,
                    flush=True,
                )

        if args.transport == "zenoh":
            from .execute.zenoh_run import execute_over_zenoh

            return execute_over_zenoh(
                plan, cell, Path(args.log_dir), args.time_scale, progress=progress, world=world, vision=vision
            )
        observe = None if recorder is None else (lambda w: recorder(w.scene.time, w.scene.data))
        return execute(plan, cell, progress=progress, world=world, vision=vision, observe=observe)

    try:
        attempts = run_replanning(
            data,
            cell,
            world,
            run,
            vision,
            RubikOptions(solver_time=args.solver_time),
            args.replans,
            str(Path(args.cell).resolve()) if args.cell else None,
        )
    finally:
        if recorder is not None:
            written = recorder.close()
            print(f"video: {recorder.frames} frames → {written}", file=sys.stderr)
    result = attempts[-1].result
    earlier = [
        {
            "why": a.why,
            "status": a.result.status.value,
            "reason": a.result.reason,
            "planned_duration_s": round(a.result.planned_duration, 3),
            "executed_duration_s": round(a.result.sim_time, 3),
        }
        for a in attempts[:-1]
    ]
    report = result.to_dict() | {"why": attempts[-1].why, "replanned": earlier}
    if seen is not None:
        report |= {"seen_facelets": seen.facelets, "localize": seen.to_dict()}
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        if sys.stderr.isatty():
            print(file=sys.stderr)
        if seen is not None:
            print(
                f"Localize: read {seen.facelets} ({seen.looks} look(s)); cube centre at "
                f"{', '.join(f'{v * 1000:.1f}' for v in seen.pose[:3, 3])} mm"
            )
        for before, attempt in zip(attempts, attempts[1:]):
            print(f"{before.result.status.value}: {before.result.reason}")
            print(f"then: {attempt.why}")
        print(_run_text(result, [a.name for a in cell.arms]))
    return 0 if result.solved else 1


def _recorder(path: str, world, cell):
    """A video recorder watching the cell from beside the handling point."""
    from ..sim.video import Viewpoint, VideoRecorder

    fps = 10.0 if path.lower().endswith(".gif") else 20.0
    return VideoRecorder(path, world.scene.model, Viewpoint(tuple(cell.handling_point)), fps=fps)


def _run_text(result, arms: list[str]) -> str:
    lines = [f"{'step':>4}  {'skill':<9} {'arm':<6} {'planned':>8} {'executed':>8} {'peak F':>7} {'peak τ':>7}  result"]
    for s in result.steps:
        executed = "-" if s.executed_duration is None else f"{s.executed_duration:7.2f}s"
        force = f"{s.values['peak_force_N']:6.1f}N" if "peak_force_N" in s.values else "-"
        torque = f"{s.values['peak_torque_Nm']:5.2f}Nm" if "peak_torque_Nm" in s.values else "-"
        lines.append(
            f"{s.index:>4}  {s.skill:<9} {arms[s.arm] if s.arm is not None else '-':<6} "
            f"{s.planned_duration:7.2f}s {executed:>8} {force:>7} {torque:>7}  {s.status}: {s.detail}"
        )
    lines.append(f"{result.status.value}: {result.reason}")
    lines.append(
        f"  executed {result.sim_time:.1f} s of simulated time for {result.planned_duration:.1f} s planned "
        f"({result.wall_time:.0f} s of wall time); {result.regrasps} re-grasp(s); "
        f"final cube {result.final_facelets}"
    )
    return "\n".join(lines)


def cmd_grasps(args: argparse.Namespace) -> int:
    from .show import grasps_svg

    Path(args.output).write_text(grasps_svg())
    print(f"48 grasps → {args.output}")
    return 0
