"""`manipla agents router`: the Zenoh router a system's hosts connect to, as the system file says.

Across hosts every process group is a client of one router (see
zenoh_settings). With zenoh.tls the router presents the `router`
certificate, takes only links whose certificate the CA signed, and enforces
the system's access control (see access) on what each client sends: it is
where a client's messages are checked, since the clients it forwards them
to see only the router's name on the link. The same configuration can be
printed for Zenoh's own router (`zenohd -c FILE`); this command runs it in
a Zenoh session in router mode, until Ctrl-C or SIGTERM.
"""

from __future__ import annotations

import json
import signal
import threading
from collections.abc import Callable, Sequence
from pathlib import Path

from .access import of_system
from .launcher import load_system, zenoh_settings
from .zenoh_settings import ZenohSettings, ZenohSettingsError
from .zenoh_tls import ROUTER
from .zenoh_transport import session_entries


def nested(entries: dict[str, object]) -> dict:
    """Configuration entries (path ↦ value) as one configuration document."""
    document: dict = {}
    for path, value in entries.items():
        *parents, last = path.split("/")
        node = document
        for part in parents:
            node = node.setdefault(part, {})
        node[last] = value
    return document


def router_entries(system_file: Path, listen: Sequence[str]) -> dict:
    """The router's whole Zenoh configuration for this system, listening on `listen`."""
    data = load_system(system_file)
    settings = zenoh_settings(data, system_file)
    try:
        ZenohSettings.parse({"listen": list(listen), **({"tls": settings.tls.to_json()} if settings.tls else {})})
    except ZenohSettingsError as exc:
        raise ValueError(str(exc).replace("zenoh.listen", "--listen", 1)) from None
    if settings.tls is None:
        return nested(session_entries(listen, (), "router"))
    settings.tls.check(ROUTER)
    return nested(session_entries(listen, (), "router", settings.tls, ROUTER, of_system(data, settings.prefix)))


def run_router(config: dict, listen: Sequence[str], status: Callable[[str], None] = print) -> int:
    import zenoh

    stop = threading.Event()
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        session = zenoh.open(zenoh.Config.from_json5(json.dumps(config)))
    except zenoh.ZError as exc:
        raise ValueError(f"--listen: zenoh cannot open the router on {', '.join(listen)}: {exc}") from None
    try:
        status(f"router listening on {', '.join(listen)} (Ctrl-C stops it)")
        while not stop.wait(0.5):
            pass
    finally:
        session.close()
        for s, handler in previous.items():
            signal.signal(s, handler)
    return 0
