"""System files and the launcher: which agents, which kernels, which transport.

A system file (YAML) lists agents with a role, a kernel factory
("module:function") and its arguments; optionally a `world` (the simulated
cell, see manipla.sim.world) and `zenoh` settings (see zenoh_settings); its
schema and the field names before the units were in them: systemfile. A
factory that takes a `world` argument is given the world of the process it
runs in.

In-process, the launcher builds one System with one shared world for every
agent and runs it lock-stepped (until the UI, if there is one, has seen the
task end). With Zenoh it starts one process per `process` group (an agent
is its own group unless it names one) — `python -m manipla.agents.process`
— each with a world of the arms whose EDPs it hosts. So EDPs in separate
processes each own a one-arm world (the arms cannot touch), and a VSP runs
in the process of the arm it senses, reading the same world as its EDP;
put every EDP and VSP in one group for one shared world over Zenoh too. The
launcher shows the agents' states from their heartbeats and on Ctrl-C (or
at the end, or when the UI's process ends) stops them cleanly; each process
writes its own run log.
"""

from __future__ import annotations

import ctypes
import importlib
import inspect
import math
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

import yaml

from ..inputs.formats import check_schema
from .agent import MAX_CLOCK_SKEW, Agent, Kernel, Role
from .lifecycle import State
from .messages import Heartbeat, MessageError, decode
from .realtime import MAX_TIME_SCALE
from .registry import is_kernel_factory
from .runlog import PAYLOAD_LIMIT
from .system import System
from .systemfile import SCHEMA, SystemFileError, check_world, normalise
from .wake_latency import check as check_wake_latency
from .zenoh_settings import ZenohSettings, ZenohSettingsError
from .zenoh_tls import OPERATOR, ROUTER

PR_SET_PDEATHSIG = 1  # prctl option (linux/prctl.h)


NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_-]*")  # names topics, log files and a command-line argument
TOP_KEYS = set(SCHEMA["properties"])
AGENT_KEYS = set(SCHEMA["properties"]["agents"]["items"]["properties"])
STARTUP_MAX = 600.0  # s: the longest start-up grace an agent may give the peers it watches
# s a process's agents wait by default for the peers they watch to start (the Kernel's 5 s is for
# one process, where all start at once): processes start side by side, and one importing MuJoCo
# took more than 5 s on a loaded two-core machine, so the demo's MP went safe before its run began
PROCESS_STARTUP = 30.0
CYCLE_RANGE = (1e-5, 1.0)  # s: a loop faster than 10 µs cannot keep time; slower than 1 s is no control loop
PERIOD_MAX = 10.0  # s
MAX_ALIASES = 64  # YAML aliases a system file may use (an alias bomb expands exponentially)
SKEW_MAX = 60.0  # s: the most max_clock_skew_s may allow


class _StrictLoader(yaml.SafeLoader):
    """Safe YAML that refuses a key given twice in one mapping and more than MAX_ALIASES aliases."""

    def __init__(self, stream):
        super().__init__(stream)
        self.aliases = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            self.aliases += 1
            if self.aliases > MAX_ALIASES:
                raise yaml.YAMLError(f"more than {MAX_ALIASES} aliases (an alias bomb?)")
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if key in seen:
                raise yaml.YAMLError(f"the key {key!r} is given twice (line {key_node.start_mark.line + 1})")
            seen.add(key)
        return super().construct_mapping(node, deep)


def _read_yaml(path: Path):
    loader = _StrictLoader(path.read_text())
    try:
        data = loader.get_single_data()
    finally:
        loader.dispose()
    _refuse_cycles(data, [])
    return data


def _refuse_cycles(value, inside: list) -> None:
    """YAML lets an alias name the list or mapping it is in; nothing downstream could use that."""
    if isinstance(value, (dict, list)):
        if any(value is outer for outer in inside):
            raise yaml.YAMLError("an alias refers to the list or mapping it is in")
        inside.append(value)
        for item in value.values() if isinstance(value, dict) else value:
            _refuse_cycles(item, inside)
        inside.pop()


def load_system(path: str | Path) -> dict:
    """The system file at `path`, checked, with the deprecated field names replaced by the new ones."""
    path = Path(path)
    if not path.is_file():
        raise SystemFileError(f"{path}: system file not found")
    try:
        data = _read_yaml(path) or {}
    except UnicodeDecodeError:
        raise SystemFileError(f"{path.name}: not a text file (UTF-8)") from None
    except yaml.YAMLError as exc:
        raise SystemFileError(f"{path.name}: not valid YAML ({exc})") from None
    except RecursionError:
        raise SystemFileError(f"{path.name}: not valid YAML (an alias refers to itself)") from None
    if not isinstance(data, dict):
        raise SystemFileError("(top level): a system file is a mapping (agents, cycle_s, world, zenoh, ...)")
    data = normalise(data, path.name)
    check_system(data, path)
    return data


def check_system(data: dict, path: Path) -> None:
    """Every check of the system document (new field names) of the file at `path` (TLS paths are
    relative to its folder): the launcher's own, whose messages say more, then the schema."""
    unknown = sorted(set(map(str, data)) - TOP_KEYS)
    if unknown:
        raise SystemFileError(f"(top level): unknown field(s) {unknown}; allowed: {sorted(TOP_KEYS)}")
    cycle = _positive_seconds(data.get("cycle_s", 0.001), "cycle_s")
    if not CYCLE_RANGE[0] <= cycle <= CYCLE_RANGE[1]:
        raise SystemFileError(f"cycle_s: {cycle} s is outside {CYCLE_RANGE[0]}..{CYCLE_RANGE[1]} s")
    agents = data.get("agents")
    if not isinstance(agents, list) or not agents:
        raise SystemFileError("agents: must be a non-empty list")
    for i, spec in enumerate(agents):
        _check_agent(spec, f"agents[{i}]", cycle)
    names = [spec["name"] for spec in agents]
    if len(set(names)) != len(names):
        repeated = next(i for i, name in enumerate(names) if name in names[:i])
        raise SystemFileError(f"agents[{repeated}].name: agent names must be unique, got {names}")
    if not isinstance(data.get("realtime_priority", False), bool):
        raise SystemFileError("realtime_priority: must be true or false")
    if data.get("wake_latency_us") is not None:
        try:
            check_wake_latency(data["wake_latency_us"])
        except ValueError as exc:
            raise SystemFileError(f"wake_latency_us: {exc}") from None
    if "world" in data:
        check_world(data["world"])
    if "max_clock_skew_s" in data and _positive_seconds(data["max_clock_skew_s"], "max_clock_skew_s") > SKEW_MAX:
        raise SystemFileError(f"max_clock_skew_s: {data['max_clock_skew_s']} s is more than {SKEW_MAX:.0f} s")
    if "time_scale" in data:
        scale = _positive_seconds(data["time_scale"], "time_scale", "a positive number")
        if scale > MAX_TIME_SCALE:
            raise SystemFileError(
                f"time_scale: {scale} is more than {MAX_TIME_SCALE:g} (a 0.1 s "
                "period would take less wall time than one cycle's work)"
            )
    _check_zenoh(data, path)
    check_schema(data, SCHEMA, SystemFileError)


def time_scale(data: dict) -> float:
    """Seconds of the agents' clock per second of the wall clock (time_scale, default 1)."""
    return float(data.get("time_scale", 1.0))


def _check_zenoh(data: dict, path: Path) -> None:
    try:
        settings = zenoh_settings(data, path)
    except ZenohSettingsError as exc:
        raise SystemFileError(str(exc)) from None
    reserved = sorted(set(groups(data)) & {ROUTER, OPERATOR})
    if settings.tls is not None and reserved:
        where = next(
            f"agents[{i}].{'process' if 'process' in spec else 'name'}"
            for i, spec in enumerate(data["agents"])
            if spec.get("process", spec["name"]) == reserved[0]
        )
        raise SystemFileError(
            f"{where}: process group {reserved[0]!r}: with zenoh.tls the name is the "
            f"{reserved[0]}'s identity (its certificate's); name the group otherwise"
        )


def zenoh_settings(data: dict, path: Path) -> ZenohSettings:
    """The `zenoh` section of the system file at `path` (TLS paths are relative to its folder)."""
    return ZenohSettings.parse(data.get("zenoh"), path.resolve().parent)


def clock_skew(data: dict) -> float:
    """How far ahead of a receiver's clock a message may be stamped (max_clock_skew_s)."""
    return float(data.get("max_clock_skew_s", MAX_CLOCK_SKEW))


def cycle_of(data: dict) -> float:
    """The system's cycle in seconds (cycle_s, default 0.001)."""
    return float(data.get("cycle_s", 0.001))


def _positive_seconds(value, where: str, what: str = "a positive number of seconds") -> float:
    """A positive, finite number; YAML reads 2e-3 (no dot) as a string, so numeric strings count too."""
    try:
        seconds = float(value) if isinstance(value, (int, float, str)) and not isinstance(value, bool) else math.nan
    except ValueError:
        seconds = math.nan
    if not 0 < seconds < math.inf:
        raise SystemFileError(f"{where}: must be {what}, got {value!r}")
    return seconds


def _check_agent(spec, where: str, cycle: float) -> None:
    if not isinstance(spec, dict):
        raise SystemFileError(f"{where}: must be a mapping (name, role, kernel, args, period_s, process)")
    for key in ("name", "role", "kernel"):
        if key not in spec:
            raise SystemFileError(f"{where}: has no {key!r}")
    unknown = sorted(set(map(str, spec)) - AGENT_KEYS)
    if unknown:
        raise SystemFileError(f"{where}: unknown field(s) {unknown}; allowed: {sorted(AGENT_KEYS)}")
    if not isinstance(spec["name"], str) or not NAME.fullmatch(spec["name"]):
        raise SystemFileError(
            f"{where}.name: must be letters, digits, '_' or '-' (it names topics), got {spec['name']!r}"
        )
    if spec["role"] not in Role.__members__:
        raise SystemFileError(f"{where}.role: {spec['role']!r} is not one of {', '.join(Role.__members__)}")
    kernel = spec["kernel"]
    if not isinstance(kernel, str) or kernel.count(":") != 1 or not all(kernel.split(":")):
        raise SystemFileError(f"{where}.kernel: must be 'module:function', got {kernel!r}")
    if not isinstance(spec.get("args", {}), dict):
        raise SystemFileError(f"{where}.args: must be a mapping of the kernel's arguments")
    if "process" in spec and not (isinstance(spec["process"], str) and NAME.fullmatch(spec["process"])):
        raise SystemFileError(
            f"{where}.process: must be letters, digits, '_' or '-' (it names a log file), got {spec['process']!r}"
        )
    if "startup_s" in spec and _positive_seconds(spec["startup_s"], f"{where}.startup_s") > STARTUP_MAX:
        raise SystemFileError(f"{where}.startup_s: {spec['startup_s']} s is longer than {STARTUP_MAX:.0f} s")
    period = _positive_seconds(spec.get("period_s", 0.001), f"{where}.period_s")
    if period > PERIOD_MAX:
        raise SystemFileError(f"{where}.period_s: {period} s is longer than {PERIOD_MAX} s")
    ratio = period / cycle
    if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-9:
        raise SystemFileError(f"{where}.period_s: {period} s is not a whole multiple of the cycle {cycle} s")


def groups(data: dict) -> dict[str, list[dict]]:
    """Process group ↦ its agents' specs, in file order."""
    out: dict[str, list[dict]] = {}
    for spec in data["agents"]:
        out.setdefault(spec.get("process", spec["name"]), []).append(spec)
    return out


def build_world(data: dict, arms=None):
    """The system's world (all arms, or only `arms`), or None if it describes none."""
    if "world" not in data:
        return None
    from ..sim import World

    return World.from_spec(data["world"], arms)


def build_agent(spec: dict, world=None, wall_clock: bool = False) -> Agent:
    """The agent a spec describes. A factory that takes `world` is given the process's world, and
    one that takes `wall_clock` is told whether the loop runs on the wall clock (over Zenoh)."""
    spec = normalise({"agents": [spec]}, f"agent {spec.get('name')}")["agents"][0]
    module, _, function = spec["kernel"].partition(":")
    if any(not part.isidentifier() for part in module.split(".")) or not function.isidentifier():
        raise SystemFileError(f"agent {spec['name']}: kernel {spec['kernel']!r} is not 'package.module:function'")
    try:
        factory = getattr(importlib.import_module(module), function)
    except (ImportError, AttributeError) as exc:
        raise SystemFileError(f"agent {spec['name']}: kernel {spec['kernel']!r} not found ({exc})") from None
    if not is_kernel_factory(factory):
        raise SystemFileError(
            f"agent {spec['name']}: {spec['kernel']!r} is not a kernel factory (a function "
            "declared with manipla.agents.registry.kernel_factory)"
        )
    args = dict(spec.get("args", {}))
    signature = inspect.signature(factory)
    if world is not None and "world" in signature.parameters:
        args["world"] = world
    if "wall_clock" in signature.parameters:
        args["wall_clock"] = wall_clock
    try:
        signature.bind(**args)
    except TypeError as exc:
        raise SystemFileError(f"agent {spec['name']}: bad arguments for {spec['kernel']}: {exc}") from None
    _check_numbers(spec, signature, args)
    try:
        kernel = factory(**args)
    except (TypeError, ValueError) as exc:
        raise SystemFileError(f"agent {spec['name']}: {spec['kernel']} refused its arguments: {exc}") from None
    if not isinstance(kernel, Kernel):
        raise SystemFileError(f"agent {spec['name']}: {spec['kernel']} did not return a Kernel")
    if "startup_s" in spec:  # across hosts the peers a process watches may come up much later
        kernel.startup = float(spec["startup_s"])
    elif wall_clock:
        kernel.startup = max(kernel.startup, PROCESS_STARTUP)
    return Agent(spec["name"], Role[spec["role"]], kernel, period=float(spec.get("period_s", 0.001)))


def _check_numbers(spec: dict, signature: inspect.Signature, args: dict) -> None:
    """Arguments the factory declares as numbers must be finite numbers (a YAML `deadline: soon`
    would otherwise fail deep inside a running agent)."""
    for name, value in args.items():
        parameter = signature.parameters.get(name)
        annotation = str(parameter.annotation) if parameter is not None else ""
        if annotation in ("float", "int", "<class 'float'>", "<class 'int'>"):
            number = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
            if not number:
                raise SystemFileError(f"agent {spec['name']}: args.{name} must be a finite number, got {value!r}")


def build_system(data: dict, log_path: Path | None = None, payload_limit: int = PAYLOAD_LIMIT) -> System:
    """Every agent in one System, sharing one world; the log starts with the system itself
    (what replay needs to build an agent again); it keeps bodies up to `payload_limit` bytes whole."""
    data = normalise(data)
    world = build_world(data)
    agents = [build_agent(s, world) for s in data["agents"]]
    for agent in agents:
        agent.max_skew = clock_skew(data)
    system = System(
        agents,
        cycle=cycle_of(data),
        log_path=log_path,
        worlds=[] if world is None else [world],
        payload_limit=payload_limit,
    )
    system.log.write("system", 0.0, spec=data)
    return system


def ui_done(system: System) -> bool:
    """True once every UI agent of the system has finished its work (and there is one)."""
    uis = [a for a in system.agents.values() if a.role is Role.UI]
    return bool(uis) and all(a.current is None for a in uis)


def run_in_process(
    data: dict, duration: float, log_path: Path | None = None, payload_limit: int = PAYLOAD_LIMIT
) -> System:
    system = build_system(data, log_path, payload_limit)
    system.start()
    system.run(duration, until=ui_done)
    system.stop()
    return system


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def process_argv(
    system_file: Path, group: str, settings: ZenohSettings, duration: float, log: Path, realtime: dict | None = None
) -> list[str]:
    """The command line of one group's process on these session settings."""
    realtime = realtime or {}
    endpoints = [
        *(a for e in settings.listen for a in ("--listen", e)),
        *(a for e in settings.connect for a in ("--connect", e)),
    ]
    flags = [
        *(["--realtime"] if realtime.get("realtime_priority") else []),
        *([] if realtime.get("wake_latency_us") is None else ["--wake-latency-us", str(realtime["wake_latency_us"])]),
    ]
    return [
        sys.executable,
        "-m",
        "manipla.agents.process",
        str(system_file),
        group,
        *endpoints,
        "--mode",
        settings.mode,
        "--prefix",
        settings.prefix,
        "--duration",
        str(duration),
        "--log",
        str(log),
        *flags,
    ]


def die_with_parent(parent: int):
    """A preexec function: the child is sent SIGTERM (its orderly stop) when the launcher dies,
    however it dies (Linux's parent-death signal); a launcher already gone stops it at once."""
    # prctl is looked up here, in the launcher: between fork and exec the child (of a process with
    # Zenoh's threads running) only calls it, never the dynamic loader.
    prctl = ctypes.CDLL(None, use_errno=True).prctl if sys.platform.startswith("linux") else None

    def arm() -> None:
        if prctl is not None:
            prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
        if os.getppid() != parent:
            os._exit(1)

    return arm


def stop_children(children: dict[str, subprocess.Popen]) -> None:
    for child in children.values():
        if child.poll() is None:
            child.send_signal(signal.SIGTERM)
    for child in children.values():
        try:
            child.wait(timeout=5)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()


def end_parent_run(children: dict[str, subprocess.Popen], error_files: dict, agents, transport, log) -> None:
    """The end of a run whose parent process hosts some agents and started the others: the children
    stopped, their error files closed, the parent's agents shut down in order (each says goodbye),
    then its session and its log closed."""
    stop_children(children)
    for handle in error_files.values():
        handle.close()
    for agent in agents:
        if agent.state is not State.FINALIZED:
            agent.transition("shutdown")
    transport.close()
    log.close()


def share(data: dict, only: Sequence[str] | None, where: str) -> dict[str, list[dict]]:
    """The process groups this host runs: all of them, or `only` (a host's share, which needs
    the groups to be clients of a router: peers on different hosts do not route for each other)."""
    plan = groups(data)
    if only is None:
        return plan
    unknown = [g for g in only if g not in plan]
    if unknown:
        raise SystemFileError(f"--groups: no process group {unknown[0]!r} in {where}; its groups: {', '.join(plan)}")
    if set(only) != set(plan) and (data.get("zenoh") or {}).get("mode", "peer") != "client":
        raise SystemFileError(
            "--groups: a host's share of a system runs as clients of a router (a zenoh section "
            "with mode: client and connect: [the router]); peers on different hosts do not "
            "route for each other"
        )
    return {g: plan[g] for g in plan if g in only}


def run_zenoh(
    system_file: Path,
    duration: float,
    log_dir: Path,
    status=print,
    overrides: dict | None = None,
    on_listen=None,
    only: Sequence[str] | None = None,
) -> dict[str, int]:
    """One process per group (of `only`, if given: this host's share); returns each process's exit
    code. `overrides` switch on realtime_priority or set wake_latency_us whatever the system file
    says; `on_listen` is told every endpoint the run's sessions listen on before any starts.
    Ctrl-C or SIGTERM stops the agents in order."""
    from .access import of_system
    from .status import SETTINGS_FILE, save_settings
    from .zenoh_transport import ZenohTransport, settings_config

    data = load_system(system_file)
    plan = share(data, only, str(system_file))
    sessions = zenoh_settings(data, system_file).sessions(free_port, list(plan))
    access = None if sessions.launcher.tls is None else of_system(data, sessions.launcher.prefix)
    for settings in sessions.groups.values():  # a missing certificate fails here, before anything starts
        if settings.tls is not None:
            settings.tls.check(settings.identity)
    logs = {g: log_dir / f"{g}.jsonl" for g in plan}
    try:
        log_dir.mkdir(parents=True, exist_ok=True)
        for path in logs.values():
            path.unlink(missing_ok=True)  # a summary must not read an earlier run's log
        save_settings(sessions.operator, log_dir, access, system=system_file)
    except OSError as exc:
        raise ValueError(f"log folder {log_dir}: {exc.strerror or exc}") from None
    states: dict[str, str] = {}
    names = [s["name"] for specs in plan.values() for s in specs]
    ui_groups = {g for g, specs in plan.items() if any(s["role"] == "UI" for s in specs)}
    children: dict[str, subprocess.Popen] = {}
    main_thread = threading.current_thread() is threading.main_thread()  # only it may set handlers
    previous_term = signal.signal(signal.SIGTERM, _interrupt) if main_thread else None
    hub = None
    if on_listen is not None:
        on_listen(sessions.listening())
    try:
        hub = ZenohTransport(settings_config(sessions.launcher, access), prefix=sessions.launcher.prefix)
        hub.subscribe("heartbeat/*", lambda raw, origin: _note_heartbeat(raw, states, origin))
        for g in plan:
            children[g] = subprocess.Popen(
                process_argv(system_file, g, sessions.groups[g], duration, logs[g], overrides),
                preexec_fn=die_with_parent(os.getpid()),
            )
        deadline = time.time() + duration + 10
        while any(c.poll() is None for c in children.values()) and time.time() < deadline:
            time.sleep(0.2)
            hub.deliver()
            status("  ".join(f"{n}: {states.get(n, 'starting')}" for n in names))
            if ui_groups and all(children[g].poll() is not None for g in ui_groups):
                break  # the UI has seen the task end: the session is over
    except KeyboardInterrupt:
        status("stopping agents…")
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous_term)
            previous_int = signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C waits for the stop
        stop_children(children)
        if main_thread:
            signal.signal(signal.SIGINT, previous_int)
        if hub is not None:
            hub.close()
        (log_dir / SETTINGS_FILE).unlink(missing_ok=True)
    return {g: c.returncode for g, c in children.items()}


def _interrupt(*_) -> None:
    raise KeyboardInterrupt  # SIGTERM stops the launcher the way Ctrl-C does


def _note_heartbeat(raw: bytes, states: dict[str, str], origin: str) -> None:
    """Record a heartbeat's state; anything else on a heartbeat topic, or an envelope under another
    sender's name, is ignored."""
    try:
        envelope, beat = decode(raw)
    except MessageError:
        return
    if isinstance(beat, Heartbeat) and envelope.sender == origin:
        states[envelope.sender] = beat.state
