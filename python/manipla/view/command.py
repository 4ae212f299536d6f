"""`manipla view FILE [--host H] [--port P]`: serve the viewer until Ctrl-C."""

from __future__ import annotations

import argparse
import sys
import threading


def add_parser(sub) -> None:
    p = sub.add_parser("view", help="show a plan or a run in 3-D in the browser, with a timeline")
    p.add_argument("file", help="a Rubik plan, a fixture plan, a closed-chain trajectory or an agents run log")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=8080, help="port (default 8080; the next free one if taken)")
    p.set_defaults(func=cmd_view)


def cmd_view(args: argparse.Namespace) -> int:
    from . import open_viewer

    if not 0 <= args.port <= 65535:
        raise ValueError(f"--port: {args.port} is not a port number (0–65535)")
    viewer = open_viewer(args.file, host=args.host, port=args.port)
    print(f"{viewer.kind} view of {args.file}: {viewer.url}  (Ctrl-C to stop)", flush=True)
    try:
        threading.Event().wait()
    except KeyboardInterrupt:
        print("stopped", file=sys.stderr)
    finally:
        viewer.close()
    return 0
