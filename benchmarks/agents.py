"""The agent framework's transports and loops, measured.

    python benchmarks/agents.py [--only tls|flood|partition]

Prints: round-trip latency MP → ECP → EDP → MP through the in-process bus and
through Zenoh on loopback (three processes, each relaying in its subscriber
callback), and that round trip on mutual TLS with the access control
against plain TCP, as a ratio (`--only tls` measures just that); the period jitter of an EDP on MuJoCo run by the wall-clock
runner at 500 Hz and 1 kHz; messages per second sustained (encode, send,
receive, decode); the time from killing an EDP process to the MP's
fault; an EDP process's periods and memory under a 10 s flood of bad
messages, beside the same 10 s without one (`--only flood`); and the time
each side of a partition between two hosts takes to reach its safe state
(`--only partition`: two network namespaces made for it, root needed).
Every message is a real encoded Envelope. The round trip and the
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
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import zenoh

from manipla.agents import Agent, Command, Heartbeat, Role, decode, encode
from manipla.agents.access import access_control
from manipla.agents.kernels import mujoco_edp
from manipla.agents.launcher import free_port, process_argv
from manipla.agents.realtime import RealtimeRunner
from manipla.agents.runlog import RunLog
from manipla.agents.scheduling import RealtimeScheduling
from manipla.agents.transport import InProcessBus
from manipla.agents.wake_latency import WakeLatency
from manipla.agents.zenoh_settings import ZenohSettings
from manipla.agents.zenoh_tls import TlsSettings
from manipla.agents.zenoh_transport import ZenohTransport, session_config, settings_config

ROOT = Path(__file__).resolve().parents[1]
GROUPS = {"mp": ["mp"], "ecp": ["ecp"], "edp": ["edp"]}  # the round trip's agents, each a group of its own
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


def zenoh_round_trip(
    n: int = 2000, realtime: bool = False, wake_latency_us: int | None = None, certs: Path | None = None
) -> tuple[list[float], str]:
    """Round trips, and how they ran: the hub's scheduling (each relay asks for the same) and the
    system-wide wake latency."""
    scheduling = RealtimeScheduling() if realtime else None
    wake = None if wake_latency_us is None else WakeLatency(wake_latency_us)
    with wake or contextlib.nullcontext():
        samples = _zenoh_round_trip(n, scheduling, certs)
    return samples, (
        f"{'normal' if scheduling is None else scheduling.status}, "
        f"wake latency {'default' if wake is None else wake.status}"
    )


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
    relays = [
        subprocess.Popen(
            [
                sys.executable,
                "-c",
                RELAY,
                src,
                dst,
                listen,
                connect,
                "60",
                flag,
                name,
                "" if certs is None else str(certs),
                json.dumps(GROUPS),
            ],
            stdout=subprocess.PIPE,
            text=True,
            cwd=ROOT,
        )
        for src, dst, listen, connect, name in (
            ("ecp/in", "edp/in", first, endpoint, "ecp"),
            ("edp/in", "mp/in", second, f"{endpoint},{first}", "edp"),
        )
    ]
    for r in relays:
        r.stdout.readline()
    out = []
    hub.session.declare_subscriber(
        hub.key("mp/in"), lambda s: out.append(time.perf_counter() - decode(bytes(s.payload.to_bytes()))[1].args["t"])
    )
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


def tls_against_tcp(n: int = 2000, realtime: bool = False) -> tuple[list[float], list[float]]:
    """The Zenoh round trip on plain TCP, then on mutual TLS with the access control; `realtime`:
    every process under SCHED_FIFO and the CPUs' wake latency held at 0 µs (the target's settings)."""
    from manipla.agents.certs import make

    with tempfile.TemporaryDirectory() as folder, WakeLatency(0) if realtime else contextlib.nullcontext():
        make(Path(folder), list(GROUPS), 1)
        scheduling = (lambda: RealtimeScheduling()) if realtime else (lambda: None)
        return _zenoh_round_trip(n, scheduling()), _zenoh_round_trip(n, scheduling(), Path(folder))


def tls_ratio(tcp: list[float], tls: list[float]) -> str:
    p = {name: (np.median(a), np.percentile(a, 99)) for name, a in (("tcp", np.asarray(tcp)), ("tls", np.asarray(tls)))}
    return (
        f"TLS/TCP round trip: p50 {p['tls'][0] * 1e3:.3f} / {p['tcp'][0] * 1e3:.3f} ms = {p['tls'][0] / p['tcp'][0]:.2f}×, "
        f"p99 {p['tls'][1] * 1e3:.3f} / {p['tcp'][1] * 1e3:.3f} ms = {p['tls'][1] / p['tcp'][1]:.2f}×"
    )


def loop_jitter(
    rate: float, seconds: float = 3.0, realtime_priority: bool = False, wake_latency_us: int | None = None
) -> dict:
    period = 1.0 / rate
    agent = Agent("edp1", Role.EDP, mujoco_edp("edp1", period=period), period=period)
    runner = RealtimeRunner(
        [agent], InProcessBus(), cycle=period, realtime_priority=realtime_priority, wake_latency_us=wake_latency_us
    )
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
    counter = subprocess.Popen(
        [sys.executable, "-c", COUNTER, endpoint, str(count)], stdout=subprocess.PIPE, text=True, cwd=ROOT
    )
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
    except subprocess.TimeoutExpired:  # a Zenoh session can keep the interpreter from exiting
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
            procs = {
                n: subprocess.Popen(process_argv(system, n, sessions.groups[n], 6, logs[n]), cwd=ROOT) for n in logs
            }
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


FLOODER = """
import itertools, sys, time
from manipla.agents import JointTarget, encode
from manipla.agents.zenoh_transport import ZenohTransport, session_config
t = ZenohTransport(session_config(connect=[sys.argv[1]]))
seconds, flood = float(sys.argv[2]), sys.argv[3] == "1"
time.sleep(1.0)                                   # the link is up
print("flooding", flush=True)
sent, end = 0, time.time() + seconds
stale = encode("ecp1", "edp1/target", 1, time.time(), JointTarget([0.0] * 5), 7)
for i in itertools.count():
    if time.time() > end:
        break
    if not flood:
        time.sleep(0.01)
        continue
    kind = i % 4
    if kind == 0:
        t.session.put(t.key("edp1/target", "ecp1"), b"garbage %d" % i)             # not an envelope
    elif kind == 1:
        t.session.put(t.key("edp1/target", "ecp1"), stale)                        # a replay
    elif kind == 2:
        t.session.put(t.key("edp1/target", "ecp1"), encode("ecp1", "edp1/target", i, time.time(),
                                                             JointTarget([float("nan")] * 5), 8))   # a NaN order
    else:
        t.session.put(t.key(f"heartbeat/spoof{i % 5000}", f"spoof{i % 5000}"), b"x")   # new keys without end
    sent += 1
print(sent, flush=True)
"""


def rss_mb() -> float:
    """This process's resident memory (MB)."""
    return int(Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def flood(seconds: float = 10.0, sending: bool = True, realtime: bool = False) -> dict:
    """An EDP process's loop (MuJoCo, 500 Hz, its Zenoh session on loopback) while another process
    sends it as much as it can for `seconds`: garbage, replays, NaN orders and heartbeats under
    ever new names (with `sending` false, nothing: the baseline on the same machine). Its memory,
    its periods (between the starts of its cycles: a skipped cycle makes a longer one) during the
    flood, and its log. `realtime`: SCHED_FIFO and the wake latency held at 0 µs, for the EDP."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    transport = ZenohTransport(session_config(listen=[endpoint]))
    with tempfile.TemporaryDirectory() as folder:
        log = RunLog(Path(folder) / "edp1.jsonl")
        edp = Agent("edp1", Role.EDP, mujoco_edp("edp1", period=0.002, ecp="ecp1", deadline=1e9), period=0.002)
        edp.kernel.subscriptions["heartbeat/*"] = (Heartbeat,)  # it listens where the flood's new names go
        runner = RealtimeRunner(
            [edp], transport, cycle=0.002, log=log, realtime_priority=realtime, wake_latency_us=0 if realtime else None
        )
        flooder = subprocess.Popen(
            [sys.executable, "-c", FLOODER, endpoint, str(seconds), "1" if sending else "0"],
            stdout=subprocess.PIPE,
            text=True,
            cwd=ROOT,
        )
        marks: dict[str, object] = {}
        ticks: list[float] = []
        os.set_blocking(flooder.stdout.fileno(), False)

        def watch(r) -> bool:
            line = flooder.stdout.readline()
            if line == "flooding\n":
                marks.update(rss_before=rss_mb(), peak=rss_mb(), skipped_before=r.skipped, cpu=time.process_time())
            elif line.strip().isdigit():
                marks.update(sent=int(line), skipped=r.skipped, cpu=time.process_time() - marks["cpu"])
            if "rss_before" in marks:
                ticks.append(time.perf_counter())
                if len(ticks) % 250 == 0:
                    marks["peak"] = max(marks["peak"], rss_mb())
            return "sent" in marks

        runner.start()
        runner.run(seconds + 30, until=watch)
        flooder.wait()
        transport.close()
        log.close()
        period = np.diff(ticks) * 1e3
        kinds = [json.loads(x)["kind"] for x in (Path(folder) / "edp1.jsonl").read_text().splitlines()]
        return {
            "sent": marks["sent"],
            "dropped": transport.dropped,
            "cycles": len(ticks),
            "skipped": marks["skipped"] - marks["skipped_before"],
            "period_p50_ms": round(float(np.median(period)), 3),
            "period_p99_ms": round(float(np.percentile(period, 99)), 3),
            "period_max_ms": round(float(period.max()), 3),
            "cpu_s": round(marks["cpu"], 2),
            "rss_growth_mb": round(marks["peak"] - marks["rss_before"], 1),
            "state": edp.state.value,
            "rejections_logged": kinds.count("rejected"),
            "log_kb": round((Path(folder) / "edp1.jsonl").stat().st_size / 1e3),
            "scheduling": runner.scheduling,
        }


def partition_times(runs: int = 3, deadline: float = 0.25) -> list[dict]:
    """Two hosts (network namespaces made here, joined by a veth cable on 10.99.0.1/2; root needed),
    as tests/agents/test_partition.py sets them up: the router, MP and ECP on one, the arm's
    process on the other, each share started by `agents run --groups`. The cable is cut mid-motion:
    seconds from the cut to each side's safe state, and how far the arm moved once the cable was
    back (1 s later)."""
    sys.path.insert(0, str(ROOT))
    from tests.agents.faults import entries, first, joints, moved, system, write_system
    from tests.agents.netns import Namespace

    out = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            data = system(deadline)
            data["agents"] = [a for a in data["agents"] if a["role"] != "UI"]
            data["zenoh"] = {"mode": "client", "connect": ["tcp/10.99.0.1:7447"]}
            path = write_system(folder, data)
            a, b = Namespace(), Namespace()
            a.link(b, "10.99.0.1/24", "10.99.0.2/24")
            cli = [sys.executable, "-m", "manipla.cli"]
            share = ["agents", "run", str(path), "--transport", "zenoh", "--duration", "60", "--json"]
            started = [
                subprocess.Popen(
                    a.inside(*cli, "agents", "router", str(path), "--listen", "tcp/10.99.0.1:7447"),
                    stdout=subprocess.DEVNULL,
                    cwd=ROOT,
                )
            ]
            time.sleep(1.0)
            started += [
                subprocess.Popen(
                    host.inside(*cli, *share, "--groups", groups, "--log-dir", str(folder / name)),
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                    cwd=ROOT,
                )
                for host, groups, name in ((b, "cell", "b"), (a, "mp,ecp1", "a"))
            ]
            cell, mp, ecp = folder / "b" / "cell.jsonl", folder / "a" / "mp.jsonl", folder / "a" / "ecp1.jsonl"
            waited = time.time()
            while not (len(q := joints(entries(cell))) > 1 and abs(q[-1][1] - q[0][1]).max() > 0.01):
                if time.time() - waited > 60:
                    raise RuntimeError("the arm never moved: see the run logs of a test_partition run")
                time.sleep(0.05)
            cut = time.time()
            a.run("ip", "link", "set", "veth0", "down")
            time.sleep(1.5)
            joined = time.time()
            a.run("ip", "link", "set", "veth0", "up")
            time.sleep(1.0)
            end = time.time()
            for process in reversed(started):
                process.send_signal(signal.SIGTERM)
                process.wait(timeout=30)
            a.close()
            b.close()
            out.append(
                {
                    "arm_side_safe_s": first(entries(cell), "switch", agent="edp1", after="stopped")["t"] - cut,
                    "mp_side_safe_s": first(entries(mp), "switch", agent="mp", after="safe")["t"] - cut,
                    "ecp_held_s": first(entries(ecp), "switch", since=cut, agent="ecp1", after="hold")["t"] - cut,
                    "moved_after_rejoin_rad": moved(entries(cell), joined, end),
                }
            )
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--only",
        choices=["tls", "flood", "partition"],
        help="measure only this: tls, the round trip on TLS against TCP; flood, an EDP under a "
        "10 s flood; partition, two hosts cut apart",
    )
    only = parser.parse_args().only
    sys.stdout.reconfigure(line_buffering=True)
    if only == "partition":
        print_partition()
        return
    if only == "flood":
        print_flood()
        return
    for realtime in (False, True):
        how = "SCHED_FIFO, wake latency held at 0 µs" if realtime else "normal scheduling"
        tcp, tls = tls_against_tcp(realtime=realtime)
        print(f"Zenoh loopback round trip, tcp, {how}: {stats(tcp)}")
        print(f"Zenoh loopback round trip, mutual TLS and access control, {how}: {stats(tls)}")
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
            print(
                f"EDP on MuJoCo at {rate} Hz (wall-clock runner, {j['scheduling']}): lateness p99 "
                f"{j['p99_ms']:.3f} ms, max {j['max_ms']:.3f} ms over {j['cycles']} cycles"
            )
    local, remote = throughput()
    print(f"messages per second: in-process {local:,.0f}; Zenoh to another process {remote:,.0f}")
    print(f"dead EDP process seen by the MP after: {stats(detection_times())}")
    print_flood()
    print_partition()


def print_flood() -> None:
    for realtime in (False, True):
        print(f"EDP, 10 s without a flood: {json.dumps(flood(sending=False, realtime=realtime))}")
        print(f"EDP under a 10 s flood: {json.dumps(flood(realtime=realtime))}")


def print_partition() -> None:
    sys.path.insert(0, str(ROOT))
    from tests.agents.netns import namespaces_allowed

    reason = namespaces_allowed()
    if reason:
        print(f"partition: not measured ({reason})")
        return
    for run in partition_times():
        print("partition (deadline 0.25 s): " + ", ".join(f"{k} {v:.4f}" for k, v in run.items()))


if __name__ == "__main__":
    main()
