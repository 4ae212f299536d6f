"""The agent framework's transports and loops, measured.

    python benchmarks/agents.py [--only tls]

Prints: round-trip latency MP → ECP → EDP → MP through the in-process bus and
through Zenoh on loopback (three processes, each relaying in its subscriber
callback), and that round trip on mutual TLS with the access control
against plain TCP, as a ratio (`--only tls` measures just that); the period jitter of an EDP on MuJoCo run by the wall-clock
runner at 500 Hz and 1 kHz; messages per second sustained (encode, send,
receive, decode); and the time from killing an EDP process to the MP's
fault. Every message is a real encoded Envelope. The round trip and the
loops are measured under normal scheduling and SCHED_FIFO for every thread
(`realtime_priority: true` in a system file), each with the CPUs' wake-up
latency as it is and held at 0 µs (`wake_latency_us: 0`); both need
permission (root or CAP_SYS_NICE / write access to /dev/cpu_dma_latency),
and each line says when it was refused.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import zenoh

from manipla.agents import Agent, Command, Role, decode, encode
from manipla.agents.access import access_control
from manipla.agents.kernels import mujoco_edp
from manipla.agents.launcher import free_port, process_argv
from manipla.agents.realtime import RealtimeRunner
from manipla.agents.scheduling import RealtimeScheduling
from manipla.agents.transport import InProcessBus
from manipla.agents.wake_latency import WakeLatency
from manipla.agents.zenoh_settings import ZenohSettings
from manipla.agents.zenoh_tls import TlsSettings
from manipla.agents.zenoh_transport import ZenohTransport, session_config, settings_config

ROOT = Path(__file__).resolve().parents[1]
GROUPS = {"mp": ["mp"], "ecp": ["ecp"], "edp": ["edp"]}   # the round trip's agents, each a group of its own
RELAY = """
import contextlib, json, sys, time
from pathlib import Path
from manipla.agents.access import access_control
from manipla.agents.scheduling import RealtimeScheduling
from manipla.agents.zenoh_tls import TlsSettings
from manipla.agents.zenoh_transport import ZenohTransport, session_config
source, target, listen, connect, seconds, realtime, name, certs = sys.argv[1:9]
tls = TlsSettings(Path(certs) / "ca.pem", certs + "/{group}.pem", certs + "/{group}.key") if certs else None
access = access_control(json.loads(sys.argv[9]), "manipla") if certs else None
t = ZenohTransport(session_config([listen], connect.split(","), "peer", tls, name, access))  # a mesh: no scouting
t.session.declare_subscriber(t.key(source), lambda s: t.publish(target, bytes(s.payload.to_bytes()), name))
t.announce(name)
with RealtimeScheduling() if realtime == "1" else contextlib.nullcontext():
    print("ready", flush=True)
    time.sleep(float(seconds))
"""


def stats(samples_s) -> str:
    a = np.asarray(samples_s) * 1e3
    return f"median {np.median(a):.3f} ms, p99 {np.percentile(a, 99):.3f} ms, max {a.max():.3f} ms (n={a.size})"


def in_process_round_trip(n: int = 5000) -> list[float]:
    bus, out = InProcessBus(), []
    bus.subscribe("ecp/in", lambda d: bus.publish("edp/in", d))
    bus.subscribe("edp/in", lambda d: bus.publish("mp/in", d))
    bus.subscribe("mp/in", lambda d: out.append(time.perf_counter() - decode(d)[1].args["t"]))
    for i in range(n):
        bus.publish("ecp/in", encode("mp", "ecp/in", i, 0.0, Command("ping", {"t": time.perf_counter()})))
        while bus.deliver():
            pass
    return out


def zenoh_round_trip(n: int = 2000, realtime: bool = False, wake_latency_us: int | None = None,
                     certs: Path | None = None) -> tuple[list[float], str]:
    """Round trips, and how they ran: the hub's scheduling (each relay asks for the same) and the
    system-wide wake latency."""
    scheduling = RealtimeScheduling() if realtime else None
    wake = None if wake_latency_us is None else WakeLatency(wake_latency_us)
    with wake or contextlib.nullcontext():
        samples = _zenoh_round_trip(n, scheduling, certs)
    return samples, (f"{'normal' if scheduling is None else scheduling.status}, "
                     f"wake latency {'default' if wake is None else wake.status}")


def _zenoh_round_trip(n: int, scheduling, certs: Path | None = None) -> list[float]:
    """With `certs` (a folder of manipla agents certs for mp, ecp and edp) every link is mutual TLS
    and every session enforces the access control, as a system with zenoh.tls runs."""
    protocol = "tcp" if certs is None else "tls"
    endpoint = f"{protocol}/127.0.0.1:{free_port()}"
    tls = None if certs is None else TlsSettings(certs / "ca.pem", f"{certs}/{{group}}.pem", f"{certs}/{{group}}.key")
    access = None if certs is None else access_control(GROUPS, "manipla")
    hub = ZenohTransport(session_config([endpoint], (), "peer", tls, "mp", access))
    flag = "0" if scheduling is None else "1"
    first, second = (f"{protocol}/127.0.0.1:{free_port()}" for _ in range(2))
    relays = [subprocess.Popen([sys.executable, "-c", RELAY, src, dst, listen, connect, "60", flag, name,
                                "" if certs is None else str(certs), json.dumps(GROUPS)],
                               stdout=subprocess.PIPE, text=True, cwd=ROOT)
              for src, dst, listen, connect, name in (("ecp/in", "edp/in", first, endpoint, "ecp"),
                                                      ("edp/in", "mp/in", second, f"{endpoint},{first}", "edp"))]
    for r in relays:
        r.stdout.readline()
    out = []
    hub.session.declare_subscriber(hub.key("mp/in"),
                                   lambda s: out.append(time.perf_counter() - decode(bytes(s.payload.to_bytes()))[1].args["t"]))
    time.sleep(0.5)
    with scheduling or contextlib.nullcontext():
        for i in range(n):
            hub.publish("ecp/in", encode("mp", "ecp/in", i, 0.0, Command("ping", {"t": time.perf_counter()})), "mp")
            time.sleep(0.001)
        time.sleep(0.3)
    for r in relays:
        r.kill()
    hub.close()
    return out


def tls_against_tcp(n: int = 2000) -> tuple[list[float], list[float]]:
    """The Zenoh round trip on plain TCP, then on mutual TLS with the access control."""
    from manipla.agents.certs import make

    with tempfile.TemporaryDirectory() as folder:
        make(Path(folder), list(GROUPS), 1)
        return _zenoh_round_trip(n, None), _zenoh_round_trip(n, None, Path(folder))


def tls_ratio(tcp: list[float], tls: list[float]) -> str:
    p = {name: (np.median(a), np.percentile(a, 99)) for name, a in (("tcp", np.asarray(tcp)), ("tls", np.asarray(tls)))}
    return (f"TLS/TCP round trip: p50 {p['tls'][0] * 1e3:.3f} / {p['tcp'][0] * 1e3:.3f} ms = {p['tls'][0] / p['tcp'][0]:.2f}×, "
            f"p99 {p['tls'][1] * 1e3:.3f} / {p['tcp'][1] * 1e3:.3f} ms = {p['tls'][1] / p['tcp'][1]:.2f}×")


def loop_jitter(rate: float, seconds: float = 3.0, realtime_priority: bool = False,
                wake_latency_us: int | None = None) -> dict:
    period = 1.0 / rate
    agent = Agent("edp1", Role.EDP, mujoco_edp("edp1", period=period), period=period)
    runner = RealtimeRunner([agent], InProcessBus(), cycle=period, realtime_priority=realtime_priority,
                            wake_latency_us=wake_latency_us)
    runner.start()
    runner.run(seconds)
    wake = "default" if runner.wake_latency is None else runner.wake_latency.status
    return runner.jitter() | {"scheduling": f"{runner.scheduling}, wake latency {wake}"}


def throughput(count: int = 20000) -> tuple[float, float]:
    """Messages per second through the in-process bus, and to a Zenoh subscriber process.

    Zenoh's publisher blocks when the subscriber falls behind (congestion
    control BLOCK), so nothing is dropped: the rate is count over the time
    until the other process has received and decoded the last message.
    """
    bus, received = InProcessBus(), [0]
    bus.subscribe("x", lambda d: (decode(d), received.__setitem__(0, received[0] + 1)))
    message = Command("tick", {"v": 1.0})
    t0 = time.perf_counter()
    for i in range(count):
        bus.publish("x", encode("a", "x", i, 0.0, message))
        if i % 1000 == 999:
            bus.deliver()
    bus.deliver()
    in_process = received[0] / (time.perf_counter() - t0)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    hub = ZenohTransport(session_config(listen=[endpoint]))
    counter = subprocess.Popen([sys.executable, "-c", COUNTER, endpoint, str(count)], stdout=subprocess.PIPE,
                               text=True, cwd=ROOT)
    counter.stdout.readline()
    time.sleep(0.3)
    key = hub.key("x", "a")
    t0 = time.perf_counter()
    for i in range(count):
        hub.session.put(key, encode("a", "x", i, 0.0, message), congestion_control=zenoh.CongestionControl.BLOCK)
    got = int(counter.stdout.readline())
    elapsed = time.perf_counter() - t0
    hub.close()
    try:
        counter.wait(timeout=5)
    except subprocess.TimeoutExpired:   # a Zenoh session can keep the interpreter from exiting
        counter.kill()
        counter.wait()
    return in_process, got / elapsed


COUNTER = """
import sys, threading
from manipla.agents import decode
from manipla.agents.zenoh_transport import ZenohTransport, session_config
t = ZenohTransport(session_config(connect=[sys.argv[1]]))
total, n, done = int(sys.argv[2]), [0], threading.Event()
def on(sample):
    decode(bytes(sample.payload.to_bytes()))
    n[0] += 1
    if n[0] == total:
        done.set()
t.session.declare_subscriber(t.key("x"), on)
print("ready", flush=True)
done.wait(timeout=60)
print(n[0], flush=True)
"""


def detection_times(runs: int = 5) -> list[float]:
    system = ROOT / "examples" / "agents" / "supervised_arm.yaml"
    out = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as tmp:
            logs = {n: Path(tmp) / f"{n}.jsonl" for n in ("mp", "ecp1", "edp1")}
            sessions = ZenohSettings().sessions(free_port, list(logs))
            hub = ZenohTransport(settings_config(sessions.launcher))
            procs = {n: subprocess.Popen(process_argv(system, n, sessions.groups[n], 6, logs[n]), cwd=ROOT)
                     for n in logs}
            while not (logs["edp1"].exists() and '"message"' in logs["edp1"].read_text()):
                time.sleep(0.05)
            time.sleep(0.5)
            killed = time.time()
            procs["edp1"].send_signal(signal.SIGKILL)
            procs["mp"].wait(timeout=30)
            procs["ecp1"].wait(timeout=30)
            faults = [json.loads(x) for x in logs["mp"].read_text().splitlines() if '"fault"' in x]
            out.append(faults[0]["t"] - killed if faults else float("nan"))
            hub.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", choices=["tls"], help="measure only this: tls, the round trip on TLS against TCP")
    only = parser.parse_args().only
    sys.stdout.reconfigure(line_buffering=True)
    tcp, tls = tls_against_tcp()
    print(f"Zenoh loopback round trip, tcp: {stats(tcp)}")
    print(f"Zenoh loopback round trip, mutual TLS and access control: {stats(tls)}")
    print(tls_ratio(tcp, tls))
    if only == "tls":
        return
    print(f"in-process round trip MP→ECP→EDP→MP: {stats(in_process_round_trip())}")
    settings = ((False, None), (True, None), (False, 0), (True, 0))
    for realtime, wake in settings:
        samples, how = zenoh_round_trip(realtime=realtime, wake_latency_us=wake)
        print(f"Zenoh loopback round trip (3 processes, {how}): {stats(samples)}")
    for realtime, wake in settings:
        for rate in (500, 1000):
            j = loop_jitter(rate, realtime_priority=realtime, wake_latency_us=wake)
            print(f"EDP on MuJoCo at {rate} Hz (wall-clock runner, {j['scheduling']}): lateness p99 "
                  f"{j['p99_ms']:.3f} ms, max {j['max_ms']:.3f} ms over {j['cycles']} cycles")
    local, remote = throughput()
    print(f"messages per second: in-process {local:,.0f}; Zenoh to another process {remote:,.0f}")
    print(f"dead EDP process seen by the MP after: {stats(detection_times())}")


if __name__ == "__main__":
    main()
