"""`manipla view --live SYSTEM_FILE`: a running Zenoh system as it goes — the arms where their EDPs
say they are, each agent's lifecycle state and behaviour, the wrenches, the latest reports.

Three parts, each usable alone:

- `LiveState` turns the agents' messages (encoded envelopes, as they travel)
  into what the page shows: the latest joints per arm (with the EDP's
  sequence number, so a test can find the very message in the EDP's log),
  every agent's state and behaviour from its heartbeats, the latest wrench
  per topic, the last reports. It is plain Python: no Zenoh, no browser.
- `LiveFeed` is the viewer's Zenoh session and its background thread. It
  finds the run the way `manipla agents status` does — the launcher writes
  how to reach it to `<log dir>/zenoh.json` before any agent starts (the
  operator's settings: listen nowhere, connect to the launcher's session and
  to every process group's loopback endpoint) — or, for a system file whose
  zenoh section says where (clients of a router, or a launcher `listen`), from
  the file. It subscribes to heartbeats, reports, `<arm>/state` and
  `<vsp>/wrench`, and to the agents' liveliness (a process that dies is
  shown gone at once), hands each message to the LiveState and calls the
  scene about 25 times a second. It follows the log folder: when the run
  ends (the launcher removes zenoh.json) it closes its session and keeps the
  last picture; when a new run starts there it attaches to that one.
- `LiveScene` draws the system file's world (`sim.World.from_spec`, the
  MJCF arms at their bases, as the run log's scene does; for a system with
  no world section, the one-arm worlds its MuJoCo EDPs build from their own
  arguments) posed from a LiveState, and writes the panel.

The viewer only listens. Its session declares subscribers and nothing
else — no publisher, no liveliness token, no queryable — so no agent can
receive anything from it, and it listens on no port (Zenoh's scouting is
off, as in every session of manipla): it connects to the endpoints the run
recorded, on loopback unless the system file says otherwise.
"""

from __future__ import annotations

import json
import threading
import time
from collections import deque
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # viser and Zenoh are imported only once a live view opens
    import viser

    from manipla.agents.status import Reach
    from manipla.agents.zenoh_transport import ZenohTransport

REPORTS_KEPT = 8
FRAME_S = 1 / 25  # s between frames: the scene and panel are refreshed at ~25 Hz
FIND_EVERY = 0.5  # s between looks at the log folder for a run starting, ending or changing
SILENT_AFTER = 1.0  # s without a heartbeat before the panel says an agent is silent
TOPICS = ("heartbeat/*", "report/*", "*/state", "*/wrench")  # what the viewer subscribes to
EDP_KERNEL = "manipla.agents.kernels:mujoco_edp"
RETRY = {"period_init_ms": 100, "period_max_ms": 500, "period_increase_factor": 1.5}  # connect again
# soon to a group whose process has not begun to listen yet (Zenoh's default waits up to 4 s between tries)


@dataclass
class Joints:
    q: np.ndarray
    sender: str
    seq: int
    stamp: float


@dataclass
class AgentView:
    role: str
    state: str = "not heard yet"
    behaviour: str = ""
    heard: float | None = None  # wall clock of its last heartbeat (monotonic)


@dataclass
class Force:
    force: list[float]
    torque: list[float]
    sender: str
    stamp: float


@dataclass
class Seen:
    sender: str
    stamp: float
    name: str
    status: str
    detail: str = ""
    values: dict = field(default_factory=dict)


class LiveState:
    """What the viewer knows of a running system, from the messages it was handed."""

    def __init__(self, agents: dict[str, str]):
        self.lock = threading.Lock()
        self.agents = {name: AgentView(role) for name, role in agents.items()}
        self.joints: dict[str, Joints] = {}
        self.wrenches: dict[str, Force] = {}
        self.reports: deque[Seen] = deque(maxlen=REPORTS_KEPT)
        self.messages = 0
        self.refused = 0  # undecodable, or sent under another agent's name than its key says
        self._last: dict[tuple[str, str], tuple[int, int]] = {}  # (sender, topic) ↦ (session, seq)

    def handle(self, data: bytes, origin: str, now: float | None = None) -> bool:
        """Take one message as it came off the key of `origin`; False if it was refused or stale."""
        from manipla.agents.messages import EffectorState, Heartbeat, JointState, MessageError, Report, Wrench, decode

        try:
            envelope, body = decode(data)
        except MessageError:
            with self.lock:
                self.refused += 1
            return False
        now = time.monotonic() if now is None else now
        with self.lock:
            if envelope.sender != origin:
                self.refused += 1
                return False
            key, order = (envelope.sender, envelope.topic), (envelope.session, envelope.seq)
            last = self._last.get(key)
            if last is not None and last[0] == order[0] and order[1] <= last[1]:
                return False  # an older message of the same sender's session: keep the newer one
            self._last[key] = order
            self.messages += 1
            topic = envelope.topic
            if isinstance(body, Heartbeat) and topic == f"heartbeat/{envelope.sender}":
                agent = self.agents.setdefault(envelope.sender, AgentView("?"))
                agent.state, agent.behaviour, agent.heard = body.state, body.behaviour, now
            elif isinstance(body, (JointState, EffectorState)) and topic.endswith("/state"):
                self.joints[topic.removesuffix("/state")] = Joints(
                    np.asarray(body.q, float), envelope.sender, envelope.seq, envelope.stamp
                )
                if isinstance(body, EffectorState) and len(body.wrench) == 6:
                    self.wrenches[topic] = Force(
                        list(body.wrench[:3]), list(body.wrench[3:]), envelope.sender, envelope.stamp
                    )
            elif isinstance(body, Wrench):
                self.wrenches[topic] = Force(list(body.force), list(body.torque), envelope.sender, envelope.stamp)
            elif isinstance(body, Report):
                self.reports.append(
                    Seen(envelope.sender, envelope.stamp, body.name, body.status, body.detail, dict(body.values))
                )
            return True

    def lost(self, agent: str) -> None:
        """The agent's liveliness token vanished: its process (or session) is gone."""
        with self.lock:
            view = self.agents.get(agent)
            if view is not None and view.state != "finalized":
                view.state = "gone (its process's session closed)"

    def text(self, now: float | None = None) -> str:
        """The panel: each agent's state and behaviour, the wrenches, the joints, the last reports."""
        now = time.monotonic() if now is None else now
        with self.lock:
            lines = ["agents"]
            for name, a in self.agents.items():
                silent = (
                    ""
                    if a.heard is None
                    or now - a.heard < SILENT_AFTER
                    or a.state == "finalized"
                    or a.state.startswith("gone")
                    else f" (silent for {now - a.heard:.1f} s)"
                )
                lines.append(f"- {name} ({a.role}): {a.state}, {a.behaviour or '-'}{silent}")
            for topic, w in sorted(self.wrenches.items()):
                lines.append(
                    f"\n{topic}: force {np.linalg.norm(w.force):.2f} N "
                    f"({', '.join(f'{v:.2f}' for v in w.force)}), torque {np.linalg.norm(w.torque):.3f} N·m"
                )
            for arm, j in sorted(self.joints.items()):
                lines.append(f"\n{arm} joints: " + ", ".join(f"{np.degrees(v):.1f}" for v in j.q) + " °")
            if self.reports:
                lines.append("\nreports (newest last)")
                for r in self.reports:
                    values = ", ".join(f"{k} {v:g}" for k, v in r.values.items())
                    lines.append(
                        f"- {r.sender}: {r.name} {r.status}"
                        + (f" — {r.detail}" if r.detail else "")
                        + (f" ({values})" if values else "")
                    )
            return "\n".join(lines)


def world_spec(data: dict) -> dict | None:
    """The world to draw: the system file's `world` section, or — for a system without one — the
    one-arm worlds its MuJoCo EDPs build from their own arguments (each at the origin, as each EDP
    builds it); None when neither says where an arm is."""
    from manipla.agents.systemfile import block_fields, normalise_world

    if data.get("world"):
        return normalise_world(data["world"], source="the logged world")
    arms: list[dict[str, Any]] = []
    blocks: list[dict[str, Any]] = []
    for spec in data.get("agents", []):
        args = spec.get("args") or {}
        if spec.get("role") != "EDP" or spec.get("kernel") != EDP_KERNEL:
            continue
        arms.append(
            {
                "name": args.get("name", spec["name"]),
                "robot": args.get("robot", "irp6_5dof"),
                **({"q0_rad": args["q0"]} if "q0" in args else {}),
            }
        )
        if isinstance(args.get("block"), dict) and not blocks:
            blocks.append({"name": "block", **block_fields(args["block"])})
    return {"arms": arms, "blocks": blocks} if arms else None


class LiveScene:
    """The system's world in the viser scene, posed from a LiveState, and the panel."""

    title = "live"

    def __init__(self, server, data: dict, name: str):
        from .mjscene import MujocoScene
        from .runlog import _views

        self.server, self.name = server, name
        spec = world_spec(data)
        self.world = None
        if spec is not None:
            from manipla.sim import World

            self.world = World.from_spec(spec)
            self.view = MujocoScene(server, self.world.scene.model, "/cell")
        self.views = _views({"world": spec or {}})
        gui = server.gui
        gui.add_markdown(f"**live: {name}**")
        self.status = gui.add_markdown("")
        self.panel = gui.add_markdown("")
        self._shown = ("", "")

    def pose(self, state: LiveState) -> dict[str, np.ndarray]:
        """Set every drawn arm to its EDP's latest joints; returns the joints set."""
        import mujoco

        if self.world is None:
            return {}
        scene = self.world.scene
        with state.lock:
            latest = {arm: j.q for arm, j in state.joints.items() if arm in scene.arms}
        for arm, q in latest.items():
            info = scene.arm(arm)
            if len(q) == info.nq:
                scene.data.qpos[info.qpos] = q
        mujoco.mj_kinematics(scene.model, scene.data)
        return latest

    def show(self, state: LiveState, status: str) -> None:
        self.pose(state)
        if self.world is not None:
            self.view.update(self.world.scene.data)
        text = state.text()
        if (status, text) != self._shown:  # send only what changed
            self.status.content, self.panel.content = status, text
            self._shown = (status, text)


def find_run(system_file: Path, data: dict, log_dir: Path) -> tuple[Reach | None, str]:
    """(how to reach the running system, where that came from) — or (None, why not yet).

    The run recorded in `log_dir` (the launcher's zenoh.json, written before any agent starts and
    removed when the run ends) comes first; it must be a run of this system file. Without one, a
    zenoh section that says where the system is — clients of a router, or a launcher `listen` —
    is used as written."""
    from manipla.agents.access import of_system
    from manipla.agents.launcher import zenoh_settings
    from manipla.agents.status import SETTINGS_FILE, load_settings, operator
    from manipla.agents.zenoh_settings import _local

    recorded = log_dir / SETTINGS_FILE
    settings = zenoh_settings(data, system_file)
    if recorded.is_file():
        try:
            saved = json.loads(recorded.read_text())
            reach = load_settings(log_dir)
        except (OSError, ValueError) as exc:
            return None, f"{recorded} cannot be read ({exc}); waiting for a run there"
        system = saved.get("system")
        if system is not None and Path(system) != system_file.resolve():
            return None, f"{recorded} is a run of {system}, not of {system_file}; waiting for a run of it there"
        if reach.settings.prefix != settings.prefix:
            return None, (
                f"{recorded} is a run under the prefix {reach.settings.prefix!r}, not this system "
                f"file's {settings.prefix!r}; waiting"
            )
        return reach, f"the run recorded in {recorded}"
    access = None if settings.tls is None else of_system(data, settings.prefix)
    if settings.mode == "client":
        return (
            operator(settings, access),
            f"the router{'s' if len(settings.connect) > 1 else ''} "
            f"{', '.join(settings.connect)} (the system file's zenoh section)",
        )
    if settings.listen:
        reached = tuple(_local(e) for e in settings.listen) + settings.connect
        return operator(
            replace(settings, connect=reached), access
        ), f"the launcher's {', '.join(reached)} (the system file's zenoh.listen)"
    return None, (
        f"no run in {log_dir} (no {SETTINGS_FILE}): start one with `manipla agents run {system_file} "
        f"--transport zenoh --log-dir {log_dir}`; waiting"
    )


class LiveFeed:
    """The viewer's Zenoh session and the thread that feeds a LiveState and refreshes the scene."""

    def __init__(
        self, system_file: Path, data: dict, log_dir: Path, state: LiveState, on_frame=None, frame_s: float = FRAME_S
    ):
        self.system_file, self.data, self.log_dir = system_file, data, log_dir
        self.state, self.on_frame, self.frame_s = state, on_frame, frame_s
        self.prefix = ""
        self.status = "looking for the run…"
        self.transport: ZenohTransport | None = None
        self.attached = threading.Event()  # set while a session to a run is open
        self.frames = 0
        self._reach: Reach | None = None
        self._ended = False  # a run was attached to and has gone since
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="viewer-live", daemon=True)

    @property
    def reach(self):
        """How the open session reaches the run (status.Reach), or None while none is open."""
        return self._reach if self.transport is not None else None

    def start(self) -> LiveFeed:
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)
        self._detach()

    def _run(self) -> None:
        looked = -float("inf")
        while not self._stop.is_set():
            started = time.monotonic()
            if started - looked >= FIND_EVERY:
                looked = started
                self._follow()
            if self.transport is not None:
                try:
                    self.transport.deliver()
                except Exception as exc:  # a session closed under it: look for the run again
                    self.status = f"lost the session ({exc}); looking for the run again"
                    self._detach()
            if self.on_frame is not None:
                try:
                    self.on_frame(self.state, self.status)
                except Exception as exc:  # a frame that fails to draw must not stop the feed
                    self.status = f"could not draw a frame ({type(exc).__name__}: {exc})"
            self.frames += 1
            self._stop.wait(max(0.0, self.frame_s - (time.monotonic() - started)))

    def _follow(self) -> None:
        """Attach to the run the log folder (or the system file) names; detach when it is gone."""
        reach, where = find_run(self.system_file, self.data, self.log_dir)
        if reach == self._reach and self.transport is not None:
            return
        self._detach()
        if reach is None:
            self._ended = self._ended or self._reach is not None
            self.status = f"the run has ended; showing its last state. {where}" if self._ended else where
            self._reach = None
            return
        try:
            self.transport = self._open(reach)
        except Exception as exc:  # zenoh refused the session (a client's router down, a bad certificate)
            self.status = f"cannot open a session to {where}: {exc}; trying again"
            return
        self._reach, self._ended = reach, False
        self.status = f"attached to {where}, as a read-only peer that listens nowhere"
        self.attached.set()

    def _open(self, reach: Reach) -> ZenohTransport:
        from manipla.agents.zenoh_tls import OPERATOR
        from manipla.agents.zenoh_transport import ZenohTransport, settings_config

        if reach.settings.tls is not None:
            reach.settings.tls.check(OPERATOR)
        config = settings_config(reach.settings, reach.access)
        config.insert_json5("connect/retry", json.dumps(RETRY))
        transport = ZenohTransport(config, prefix=reach.settings.prefix)
        try:
            for topic in TOPICS:
                transport.subscribe(topic, self.state.handle)
            transport.watch(list(self.state.agents), self.state.lost)
        except BaseException:
            transport.close()
            raise
        return transport

    def _detach(self) -> None:
        self.attached.clear()
        if self.transport is not None:
            transport, self.transport = self.transport, None
            try:
                transport.close()
            except Exception:
                pass


@dataclass
class LiveViewer:
    server: viser.ViserServer
    scene: LiveScene
    feed: LiveFeed
    kind: str = "live"

    @property
    def url(self) -> str:
        host = self.server.get_host()
        return f"http://{'[' + host + ']' if ':' in host else host}:{self.server.get_port()}"

    def close(self) -> None:
        import contextlib
        import io

        self.feed.close()
        with contextlib.redirect_stdout(io.StringIO()):
            self.server.stop()


def load_live(system_file: str | Path) -> dict:
    """The system file, checked as `manipla agents run` checks it, with its world buildable;
    ValueError `--live: reason` otherwise."""
    from manipla.agents.launcher import SystemFileError, load_system

    path = Path(system_file)
    try:
        data = load_system(path)
    except SystemFileError as exc:
        raise ValueError(f"--live: {exc}") from None
    spec = world_spec(data)
    if spec is not None:
        from manipla.sim import World

        try:
            World.from_spec(spec)
        except ValueError as exc:
            raise ValueError(f"--live: {exc}") from None
    return data


def open_live(
    system_file: str | Path, log_dir: str | Path = "agents-log", host: str = "127.0.0.1", port: int = 8080
) -> LiveViewer:
    """Serve the live view of the system `system_file` describes, running with its logs in `log_dir`."""
    import contextlib
    import io

    import viser

    from . import _no_share, _quiet_handshakes, _stage, _view_buttons

    path = Path(system_file)
    data = load_live(path)
    log_dir = Path(log_dir)
    if log_dir.exists() and not log_dir.is_dir():
        raise ValueError(f"--log-dir: {log_dir} is not a folder")
    with contextlib.redirect_stdout(io.StringIO()):
        server = viser.ViserServer(host=host, port=port, verbose=False)
    _no_share(server)
    _quiet_handshakes()
    try:
        _stage(server)
        scene = LiveScene(server, data, path.name)
        _view_buttons(server, scene.views)
        state = LiveState({s["name"]: s["role"] for s in data["agents"]})
        feed = LiveFeed(path, data, log_dir, state, on_frame=scene.show).start()
    except BaseException:
        with contextlib.redirect_stdout(io.StringIO()):
            server.stop()
        raise
    return LiveViewer(server, scene, feed)
