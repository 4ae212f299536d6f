"""`manipla view FILE [--host H] [--port P]` and `manipla view --live SYSTEM_FILE [--log-dir DIR]`:
serve the viewer until Ctrl-C."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from . import Viewer
    from .live import LiveViewer


def add_parser(sub) -> None:
    p = sub.add_parser(
        "view", help="show a plan or a run in 3-D in the browser, with a timeline; or a running Zenoh system live"
    )
    p.add_argument(
        "file", nargs="?", help="a Rubik plan, a fixture plan, a closed-chain trajectory or an agents run log"
    )
    p.add_argument(
        "--live",
        metavar="SYSTEM_FILE",
        help="instead of a file: attach to this system while it runs over Zenoh (read-only) and show "
        "its arms, agents, wrenches and reports as they change",
    )
    p.add_argument(
        "--log-dir",
        default="agents-log",
        help="with --live: the running system's log folder, where its launcher records how to reach "
        "it (default agents-log, as agents run)",
    )
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=8080, help="port (default 8080; the next free one if taken)")
    p.set_defaults(func=cmd_view)


def cmd_view(args: argparse.Namespace) -> int:
    if not 0 <= args.port <= 65535:
        raise ValueError(f"--port: {args.port} is not a port number (0–65535)")
    if args.live is not None and args.file is not None:
        raise ValueError(f"--live: give a system file to attach to or FILE to view, not both (FILE {args.file})")
    if args.live is None and args.file is None:
        raise ValueError("FILE: give a plan or run log to view, or --live SYSTEM_FILE for a running system")
    viewer: LiveViewer | Viewer
    if args.live is not None:
        from .live import open_live

        viewer = open_live(args.live, log_dir=args.log_dir, host=args.host, port=args.port)
        what = f"live view of {args.live} (its run in {args.log_dir})"
    else:
        from . import open_viewer

        viewer = open_viewer(args.file, host=args.host, port=args.port)
        what = f"{viewer.kind} view of {args.file}"
    # Ctrl-C (SIGINT) and SIGTERM stop the viewer whatever this process inherited: a shell that
    # starts a command in the background has it ignore SIGINT, and Python then raises nothing on it
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:  # from the line on: a Ctrl-C that comes as soon as it is read still closes the server
        print(f"{what}: {viewer.url}  (Ctrl-C to stop)", flush=True)
        threading.Event().wait()
    except KeyboardInterrupt:
        print("stopped", file=sys.stderr)
    finally:
        viewer.close()
    return 0
