"""Choosing an offscreen OpenGL backend for MuJoCo's renderer.

MuJoCo picks its GL backend from ``MUJOCO_GL`` when ``mujoco`` is imported,
and a backend that fails half-way (EGL without a device, say) can leave
PyOpenGL unusable for the next one. So each candidate is tried in a child
process first — ``MUJOCO_GL`` if the user set it, else ``egl`` then
``osmesa`` — and only the one that renders is loaded here.
"""

from __future__ import annotations

import functools
import importlib
import os
import subprocess
import sys

from ..core import ManiplaError

CANDIDATES = ("egl", "osmesa")
_PROBE = """
import mujoco
model = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=".1"/></worldbody></mujoco>')
data = mujoco.MjData(model)
with mujoco.Renderer(model, 8, 8) as renderer:
    renderer.update_scene(data)
    renderer.render()
"""


class RenderingUnavailable(ManiplaError, RuntimeError):
    """No GL backend can render offscreen here; the message says why for each."""


def _probe(backend: str) -> str | None:
    """None if ``backend`` renders in a fresh process, else the reason it does not."""
    env = {**os.environ, "MUJOCO_GL": backend}
    env.pop("PYOPENGL_PLATFORM", None)
    try:
        run = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        return "probe timed out"
    if run.returncode == 0:
        return None
    lines = (run.stderr or run.stdout).strip().splitlines()
    return lines[-1] if lines else f"exit status {run.returncode}"


@functools.cache
def select_backend() -> str:
    """The first backend that renders; raises RenderingUnavailable with every reason."""
    user = os.environ.get("MUJOCO_GL")
    candidates = (user,) if user else CANDIDATES
    reasons = []
    for backend in candidates:
        reason = _probe(backend)
        if reason is None:
            return backend
        reasons.append(f"MUJOCO_GL={backend}: {reason}")
    raise RenderingUnavailable("no offscreen GL backend works: " + "; ".join(reasons))


def ensure_backend() -> str:
    """Make this process's ``mujoco.Renderer`` use the selected backend."""
    backend = select_backend()
    from mujoco.rendering.classic import gl_context

    if getattr(gl_context, "_MUJOCO_GL", None) != backend:
        # mujoco read MUJOCO_GL when it was imported; re-read it now that it is chosen.
        os.environ["MUJOCO_GL"] = backend
        importlib.reload(gl_context)
    return backend
