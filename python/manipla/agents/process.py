"""One agent in its own process on the Zenoh transport (started by the launcher).

    python -m manipla.agents.process SYSTEM.yaml NAME --connect tcp/127.0.0.1:PORT
"""

from __future__ import annotations

import argparse
import signal
import time

from .launcher import build_agent, load_system
from .realtime import RealtimeRunner
from .runlog import RunLog
from .zenoh_transport import ZenohTransport, session_config


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("system")
    parser.add_argument("name")
    parser.add_argument("--connect", required=True)
    parser.add_argument("--duration", type=float, default=5.0)
    parser.add_argument("--log", default=None)
    args = parser.parse_args()
    data = load_system(args.system)
    spec = next(s for s in data["agents"] if s["name"] == args.name)
    agent = build_agent(spec)
    transport = ZenohTransport(session_config(connect=[args.connect]))
    runner = RealtimeRunner([agent], transport, cycle=float(data.get("cycle", 0.001)), log=RunLog(args.log))
    transport.announce(agent.name)
    transport.watch(list(agent.kernel.watch), lambda peer: agent.peer_lost(peer, f"{peer}'s liveliness token vanished"))
    signal.signal(signal.SIGTERM, lambda *_: runner.stop())
    runner.start()
    runner.run(args.duration)
    agent.transition("shutdown")  # says goodbye on its heartbeat topic
    time.sleep(0.05)  # let the goodbye leave before the liveliness token does
    runner.log.close()
    transport.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
