"""The ``manipla`` console command."""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import threading
import time
from collections.abc import Sequence

from manipla.core import log_to_stderr
from manipla.core.outputs import check_writable
from manipla.cube import Cube, CubeError, random_scramble, solve
from manipla.cube import solver as cube_solver
from manipla.cube import tables as cube_tables
from manipla.cube.errors import brief
from manipla.cube.net import svg_net, text_net


def _emit(args: argparse.Namespace, data: dict, text: str) -> None:
    print(json.dumps(data, indent=2) if args.json else text)


def _field(name: str, e: CubeError) -> CubeError:
    """The same error, its message prefixed with the option it came from."""
    e.args = (f"{name}: {e}",)
    return e


def _check_int(flag: str, value: int | None, low: int, high: int, extra: str = "") -> None:
    if value is not None and not low <= value <= high:
        raise ValueError(f"{flag}: must be in {low}..{high}{extra}, got {brief(value)}")


def _check_seed(flag: str, seed: int | None) -> None:
    if seed is not None and not 0 <= seed < 2**64:
        raise ValueError(f"{flag}: must be in 0..2**64 - 1, got {brief(seed)}")


def _cube_from_args(args: argparse.Namespace) -> Cube:
    given = [x is not None for x in (args.facelets, args.moves, args.random)]
    if sum(given) != 1:
        raise ValueError("FACELETS: give exactly one of FACELETS, --moves or --random")
    _check_seed("--random", args.random)
    if args.facelets is not None:
        try:
            return Cube.from_facelets(args.facelets)
        except CubeError as e:
            raise _field("FACELETS", e) from None
    if args.moves is not None:
        try:
            return Cube.from_moves(args.moves)
        except CubeError as e:
            raise _field("--moves", e) from None
    return Cube.random(args.random)


def _add_cube_source(p: argparse.ArgumentParser) -> None:
    p.add_argument("facelets", nargs="?", help="54-character facelet string, URFDLB order, any six colour letters")
    p.add_argument("--moves", help="start from solved and apply these moves, e.g. \"R U R' U'\"")
    p.add_argument("--random", type=int, metavar="SEED", help="a uniformly random state from this seed")


def cmd_solve(args: argparse.Namespace) -> int:
    _check_int("--max-length", args.max_length, -1, cube_solver.MAX_LENGTH, " (-1: first solution)")
    _check_int("--threads", args.threads, 1, cube_solver.MAX_THREADS)
    _check_int("--within", args.within, 0, cube_solver.MAX_WITHIN)
    if math.isnan(args.timeout) or (args.timeout < 0 and args.timeout != -1):
        raise ValueError(f"--timeout: must be a number of seconds >= 0 (-1: no limit), got {args.timeout}")
    cube = _cube_from_args(args)
    max_length = None if args.max_length < 0 else args.max_length
    sol = solve(
        cube,
        max_length=max_length,
        timeout=None if args.timeout < 0 else args.timeout,
        threads=args.threads,
        cache=args.cache,
        optimal=args.optimal or args.all,
        all_solutions=args.all,
        within=args.within,
        preset=args.preset,
    )
    data = {"facelets": cube.coloured_facelets, "orientation": cube.orientation, **sol.to_dict()}
    text = (
        f"{sol}\n"
        f"{sol.length} moves (HTM), {sol.qtm} (QTM); status {sol.status}; "
        f"{sol.time_s * 1000:.2f} ms, {sol.nodes} nodes"
    )
    if sol.lower_bound is not None:
        text += f"\nproven: no solution shorter than {sol.lower_bound} moves"
        if not sol.optimal:
            text += " (optimality not proven within the time budget)"
    for alt in sol.alternatives:
        text += "\n  " + " ".join(alt)
    if args.all and not sol.enumeration_complete:
        text += "\n(the list is incomplete: the time budget or the solution limit was reached)"
    _emit(args, data, text)
    return 0 if sol.found else 1


def cmd_random(args: argparse.Namespace) -> int:
    _check_seed("--seed", args.seed)
    seed = args.seed if args.seed is not None else time.time_ns() % 2**63
    cube = Cube.random(seed)
    data: dict[str, int | str] = {"seed": seed, "facelets": cube.facelets}
    text = cube.facelets
    if args.scramble:
        scramble = " ".join(random_scramble(seed))
        data["scramble"] = scramble
        text += "\n" + scramble
    _emit(args, data, text)
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    check_writable("--svg", args.svg)
    cube = _cube_from_args(args)
    if args.svg:
        try:
            with open(args.svg, "w", encoding="utf-8") as f:
                f.write(svg_net(cube, numbers=args.numbers))
        except OSError as e:
            raise ValueError(f"--svg: {args.svg}: {e.strerror or e}") from None
    data = {
        "facelets": cube.coloured_facelets,
        "orientation": cube.orientation,
        "solved": cube.is_solved,
        **cube.cubies,
    }
    _emit(args, data, text_net(cube, colour=args.colour))
    return 0


def cmd_tables(args: argparse.Namespace) -> int:
    if args.action == "build":
        t0 = time.perf_counter()
        cube_tables.load(args.cache, progress=not args.json, optimal=True, preset=args.preset)
        seconds = time.perf_counter() - t0
    files = cube_tables.table_files(args.cache)
    rows = [{"name": f.name, "path": str(f.path), "bytes": f.size_bytes, "state": f.state} for f in files]
    total = sum(f.size_bytes or 0 for f in files)
    lines = [f"{'table':<20} {'size':>10}  state    path"]
    for f in files:
        size = f"{f.size_bytes / 2**20:.1f} MiB" if f.size_bytes is not None else "-"
        lines.append(f"{f.name:<20} {size:>10}  {f.state:<8} {f.path}")
    lines.append(f"total {total / 2**20:.1f} MiB in {cube_tables.cache_dir(args.cache)}")
    data = {"dir": str(cube_tables.cache_dir(args.cache)), "files": rows, "total_bytes": total}
    if args.action == "build":
        lines.append(f"ready in {seconds:.2f} s")
        data["seconds"] = seconds
    _emit(args, data, "\n".join(lines))
    needed = cube_tables.PRESET_FILES[args.preset]
    return 0 if args.action != "build" or all(f.state == "valid" for f in files if f.name in needed) else 1


def cmd_demo(args: argparse.Namespace) -> int:
    from manipla.demo import main as demo_main

    return demo_main(seed=args.seed, as_json=args.json, execute=not args.no_execute, chain_scene=args.chain_scene)


def cmd_schema(args: argparse.Namespace) -> int:
    from manipla import schemas

    if args.write is not None:
        try:
            written = schemas.write(args.write)
        except OSError as e:
            raise ValueError(f"--write: {args.write}: {e.strerror or e}") from None
        for path in written:
            print(path)
        return 0
    if args.format is None:
        for name, (_, _, what) in schemas.FORMATS.items():
            print(f"{name:<18} {what}")
        return 0
    print(schemas.text(args.format), end="")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="manipla", description="Planning robot manipulation tasks and running the plans."
    )
    sub = parser.add_subparsers(dest="command", required=True)

    demo = sub.add_parser("demo", help="run the main demonstration")
    demo.add_argument("--seed", type=int, default=None, help="seed of the random cube (default: from the clock)")
    demo.add_argument("--json", action="store_true", help="machine-readable output")
    demo.add_argument(
        "--no-execute",
        action="store_true",
        help="plan only: skip executing a scramble in the simulated cell (about a minute)",
    )
    demo.add_argument(
        "--chain-scene",
        default=None,
        metavar="FILE",
        help="the closed chain's scene (default: examples/chain/beam_over_box.yaml, from "
        "$MANIPLA_EXAMPLES or the checkout; skipped when not found)",
    )
    demo.set_defaults(func=cmd_demo)

    cube = sub.add_parser("cube", help="Rubik's cube model and solvers")
    csub = cube.add_subparsers(dest="cube_command", required=True)

    p = csub.add_parser("solve", help="solve a cube with the two-phase algorithm")
    _add_cube_source(p)
    p.add_argument(
        "--max-length", type=int, default=20, help="stop at the first solution this short (-1: first solution)"
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=10.0,
        help="seconds of search, after the tables are loaded; then return the best found (-1: no limit)",
    )
    p.add_argument("--optimal", action="store_true", help="prove the shortest solution (IDA* with pattern databases)")
    p.add_argument("--all", action="store_true", help="with --optimal: list every optimal solution")
    p.add_argument("--within", type=int, default=0, help="with --all: also solutions up to this many moves longer")
    p.add_argument(
        "--preset",
        choices=["small", "fast", "large"],
        default="small",
        help="tables: small (91 MiB); fast (655 MB, two-phase about twice as fast); large (886 MiB, optimal faster)",
    )
    p.add_argument("--threads", type=int, default=None, help="worker threads (default: all cores)")
    p.add_argument("--cache", default=None, help="table folder (default: $MANIPLA_CACHE or the user cache)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_solve)

    p = csub.add_parser("random", help="print a uniformly random cube state")
    p.add_argument("--seed", type=int, default=None, help="seed (default: from the clock)")
    p.add_argument("--scramble", action="store_true", help="also print a random-state scramble that reaches it")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_random)

    p = csub.add_parser("show", help="draw the net of a cube")
    _add_cube_source(p)
    p.add_argument("--colour", action="store_true", help="ANSI colour blocks instead of letters")
    p.add_argument("--svg", metavar="FILE", help="also write an SVG picture")
    p.add_argument("--numbers", action="store_true", help="label stickers with their facelet names (SVG)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_show)

    p = csub.add_parser("tables", help="list the cached table files; 'build' builds them now")
    p.add_argument("action", nargs="?", choices=["list", "build"], default="list")
    p.add_argument(
        "--preset", choices=["small", "fast", "large"], default="small", help="which preset's tables to build"
    )
    p.add_argument("--cache", default=None, help="table folder (default: $MANIPLA_CACHE or the user cache)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_tables)

    chain = sub.add_parser("chain", help="closed-chain path planning (two arms, one object)")
    chsub = chain.add_subparsers(dest="chain_command", required=True)
    from manipla.chain.command import add_parser as add_chain_plan

    add_chain_plan(chsub)

    fixture = sub.add_parser("fixture", help="reconfigurable fixture planning (supporting heads)")
    fsub = fixture.add_subparsers(dest="fixture_command", required=True)
    from manipla.fixture.command import add_parser as add_fixture_commands

    add_fixture_commands(fsub)

    rubik = sub.add_parser("rubik", help="dual-arm Rubik's cube task planning (skills, grasps, regrasps)")
    rsub = rubik.add_subparsers(dest="rubik_command", required=True)
    from manipla.rubik.command import add_parser as add_rubik_commands

    add_rubik_commands(rsub)

    agents = sub.add_parser("agents", help="the agent-based control framework (UI, MP, ECP, EDP, VSP)")
    asub = agents.add_subparsers(dest="agents_command", required=True)
    from manipla.agents.command import add_parser as add_agents_commands

    add_agents_commands(asub)

    from manipla.schemas import FORMATS

    p = sub.add_parser(
        "schema",
        help="print the JSON Schema of an input file format (no FORMAT: list them)",
        description="The JSON Schemas (draft 2020-12) the input files are checked against; "
        "units are in the field names (_m, _mm, _deg, _rad, _s, ...).",
    )
    p.add_argument("format", nargs="?", choices=list(FORMATS), help="the format")
    p.add_argument("--write", metavar="DIR", help="write every format's schema to DIR/<format>.schema.json")
    p.set_defaults(func=cmd_schema)

    from manipla.view.command import add_parser as add_view_command

    add_view_command(sub)
    return parser


def _parser_with_ctrl_c_held() -> argparse.ArgumentParser:
    """The parser, built with a Ctrl-C held until the imports are done. Building it imports
    every package's commands (seconds), and a Ctrl-C inside an extension module's initialisation
    (MuJoCo's) comes out as an ImportError, not a KeyboardInterrupt; so a Ctrl-C then is only
    noted, and raised once the parser is built. Outside the main thread, signals cannot be
    held and the parser is built as it is."""
    if threading.current_thread() is not threading.main_thread():
        return build_parser()
    held: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: held.append(signum))
    try:
        parser = build_parser()
    finally:
        signal.signal(signal.SIGINT, previous)
    if held:
        raise KeyboardInterrupt
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = _parser_with_ctrl_c_held().parse_args(argv)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    log_to_stderr()  # the packages' notes (a library compiled, real-time settings refused) as manipla: lines
    try:
        return args.func(args)
    except (CubeError, ValueError) as e:
        if getattr(args, "json", False):
            print(json.dumps({"error": {"type": type(e).__name__, "message": str(e)}}, indent=2))
        else:
            print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
