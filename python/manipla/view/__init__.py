"""`manipla view FILE`: a plan or a run in 3-D in the browser (viser), with a timeline.

`load(path)` tells which kind of file it is (and refuses, naming the
file, what it cannot show); `open_viewer` builds the scene and serves it;
`Viewer` holds the server, the scene and the timeline, for the command and
for tests that drive the timeline themselves.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Union

from ..core import InputError

WHAT = "a Rubik plan, a fixture plan, a closed-chain trajectory or an agents run log"


class ViewError(InputError):
    """A file the viewer cannot show; the message is `FILE: reason`."""


def load(path: str | Path):
    """(kind, content) of a file — the plan (a fixture plan as a PlanFile), or a run log's entries — or ViewError."""
    path = Path(path)
    if not path.exists():
        raise ViewError(f"{path}: no such file")
    if not path.is_file():
        raise ViewError(f"{path}: not a file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ViewError(f"{path}: cannot be read as text ({exc})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError:
        data = None
    if isinstance(data, dict):
        fmt = data.get("format")
        if fmt == "manipla-rubik-plan":
            return "rubik", _rubik_plan(path)
        if isinstance(fmt, str) and fmt.startswith("manipla.fixture.heads/"):
            return "fixture", _fixture_plan(path, data)
        if fmt == "manipla.chain.trajectory/1":
            return "chain", data
        if isinstance(data.get("t"), (int, float)) and "kind" in data:  # a run log of one entry
            return "runlog", [data]
        if {"t", "q", "joints"} <= data.keys():
            raise ViewError(
                f"{path}: a closed-chain trajectory without its scene (written before trajectories "
                f"carried it): write it again with `manipla chain plan SCENE --trajectory FILE`"
            )
        raise ViewError(f"{path}: a JSON file that is none of {WHAT}")
    entries = _json_lines(text)
    if entries:
        return "runlog", entries
    raise ViewError(f"{path}: not {WHAT}")


def _rubik_plan(path: Path) -> dict:
    from manipla.rubik.planfile import PlanFileError, read_plan

    try:
        return read_plan(path)
    except PlanFileError as exc:
        reason = str(exc).removeprefix(f"{path.name}: ")
        raise ViewError(f"{path}: {reason}") from None


def _fixture_plan(path: Path, data: dict):
    """The fixture plan read into types here, so that a malformed one is refused before a server starts."""
    from manipla.fixture.planfile import PlanFileError
    from manipla.fixture.planfile_read import parse_plan

    try:
        return parse_plan(data)
    except PlanFileError as exc:
        raise ViewError(f"{path}: {exc}") from None


def _json_lines(text: str) -> list[dict] | None:
    """A run log's entries (every line a JSON object with a time and a kind), else None."""
    entries = []
    for line in text.splitlines():
        if not line.strip():
            continue
        try:
            entry = json.loads(line)
        except json.JSONDecodeError:
            return None
        if not (isinstance(entry, dict) and isinstance(entry.get("t"), (int, float)) and "kind" in entry):
            return None
        entries.append(entry)
    return entries or None


def kind_of(path: str | Path) -> str:
    return load(path)[0]


if TYPE_CHECKING:  # each kind's scene is imported when a file of that kind is opened
    import viser

    from .chain import ChainScene
    from .fixture import FixtureScene
    from .rubik import RubikScene
    from .runlog import RunLogScene
    from .timeline import Timeline

Scene = Union["RubikScene", "FixtureScene", "ChainScene", "RunLogScene"]


@dataclass
class Viewer:
    server: viser.ViserServer
    scene: Scene
    timeline: Timeline
    kind: str

    @property
    def url(self) -> str:
        host = self.server.get_host()
        return f"http://{'[' + host + ']' if ':' in host else host}:{self.server.get_port()}"

    def close(self) -> None:
        self.timeline.close()
        with contextlib.redirect_stdout(io.StringIO()):  # viser's "Server stopped"
            self.server.stop()


def open_viewer(path: str | Path, host: str = "127.0.0.1", port: int = 8080) -> Viewer:
    """Read the file, start the server (on loopback unless told otherwise) and build the scene."""
    import viser

    from .timeline import Timeline

    path = Path(path)
    kind, content = load(path)
    with contextlib.redirect_stdout(io.StringIO()):  # viser's banner: the command prints its own line
        server = viser.ViserServer(host=host, port=port, verbose=False)
    _no_share(server)
    _quiet_handshakes()
    try:
        _stage(server)
        try:
            scene = _scene(kind, server, content, path)
        except ViewError:
            raise
        except ValueError as exc:  # the file is of its kind but holds nothing to show
            raise ViewError(f"{path}: {exc}") from None
        timeline = Timeline(server, f"{scene.title}: {path.name}", scene.steps, scene.show, scene.duration)
        _view_buttons(server, scene.views)
    except BaseException:
        with contextlib.redirect_stdout(io.StringIO()):
            server.stop()
        raise
    return Viewer(server, scene, timeline, kind)


def _quiet_handshakes() -> None:
    handshakes = logging.getLogger("websockets.server")
    if not any(isinstance(f, _QuietHandshakes) for f in handshakes.filters):
        handshakes.addFilter(_QuietHandshakes())


class _QuietHandshakes(logging.Filter):
    """Drop websockets' report of a connection that closed before it said anything: browsers open
    spare connections ahead of need and close them unused, which is no error of the viewer's."""

    def filter(self, record: logging.LogRecord) -> bool:
        info = record.exc_info
        if record.getMessage() != "opening handshake failed" or not info:
            return True
        cause = info[1]
        while cause is not None and not isinstance(cause, EOFError):
            cause = cause.__cause__
        return cause is None


def _stage(server) -> None:
    """z up, a floor grid, and plain lights: no environment map (in a browser without a GPU,
    preparing one stalls the page for tens of seconds)."""
    server.scene.set_up_direction("+z")
    server.scene.configure_environment_map(None)
    server.scene.add_light_hemisphere(
        "/lights/sky", sky_color=(255, 255, 255), ground_color=(120, 120, 120), intensity=1.6
    )
    server.scene.add_grid("/floor", width=4.0, height=4.0, cell_size=0.1, section_size=1.0, position=(0, 0, -0.002))


def _no_share(server) -> None:
    """No public share link: viser's page has a button that asks the server to open a tunnel to an
    outside relay, which would publish the viewer beyond this machine. The button is hidden and the
    server refuses the request (nothing is reachable from outside unless --host says so)."""
    server.gui.configure_theme(show_share_button=False)
    server.request_share_url = lambda verbose=True: None


def _scene(kind: str, server: viser.ViserServer, content, path: Path) -> Scene:
    if kind == "rubik":
        from .rubik import RubikScene

        return RubikScene(server, content)
    if kind == "fixture":
        from .fixture import FixtureScene

        return FixtureScene(server, content)
    if kind == "chain":
        from .chain import ChainScene

        return ChainScene(server, content, path)
    if kind == "runlog":
        from .runlog import RunLogScene

        return RunLogScene(server, content)
    raise ViewError(f"viewing a {kind} file is not built yet")


def _view_buttons(server, views: dict) -> None:
    """Camera presets: the first is where every new browser starts; a button per preset moves
    the browser's camera there."""
    first = next(iter(views.values()))
    server.initial_camera.position, server.initial_camera.look_at = first
    buttons = server.gui.add_button_group("view", tuple(views))

    def go(event) -> None:
        position, look_at = views[buttons.value]
        for client in [event.client] if event.client is not None else server.get_clients().values():
            client.camera.position, client.camera.look_at = position, look_at

    buttons.on_click(go)
