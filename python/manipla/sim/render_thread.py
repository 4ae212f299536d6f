"""Rendering off the control loop: a camera whose frames are drawn on a thread of its own.

A frame of the cell takes about 0.1 s on a machine without a GPU (software
GL); drawn inside an agent's loop it would stall every agent of that
process for as long — long enough for their watchers to take them for
dead. Here the loop only copies the simulation's state (microseconds) and
hands it over; the worker draws it (MuJoCo releases the GIL while it
renders) and the loop picks the finished frame up on a later period. While
the worker is busy a new state is not taken: frames are skipped, never
queued, so the camera's rate falls to what the machine can draw and the
loop keeps its period.

The GL context belongs to the thread that made it, so the worker makes the
renderer itself and is the only thread that touches it — and frees it: a
renderer left to the interpreter's exit is destroyed from another thread
and crashes the process (a process of the Zenoh demo died of SIGSEGV at
every exit), so `close` is also registered to run at exit.
"""

from __future__ import annotations

import atexit
import threading

import mujoco
import numpy as np

from .sensors import Camera


class RenderThread:
    """A camera drawing on its own thread. Raises RenderingUnavailable (from the worker) when no GL works."""

    def __init__(self, model: mujoco.MjModel, width: int, height: int, camera: str):
        self.camera = camera
        self._model = model
        self._state = mujoco.MjData(model)
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._ready = threading.Event()
        self._busy = False
        self._closed = False
        self._frame: np.ndarray | None = None
        self._failure: Exception | None = None
        self._thread = threading.Thread(target=self._work, args=(width, height), name=f"render-{camera}", daemon=True)
        self._thread.start()
        atexit.register(self.close)
        self._ready.wait()
        if self._failure is not None:
            raise self._failure

    def submit(self, data: mujoco.MjData) -> bool:
        """Hand over the current state to be drawn; False (nothing taken) while a frame is in hand."""
        with self._lock:
            if self._busy or self._closed:
                return False
            mujoco.mj_copyData(self._state, self._model, data)
            self._busy = True
        self._wake.set()
        return True

    def take(self) -> np.ndarray | None:
        """The newest finished frame, once; None when none has finished since the last take."""
        with self._lock:
            frame, self._frame = self._frame, None
        return frame

    def close(self) -> None:
        """Stop the worker, which frees its renderer in its own thread; safe to call twice."""
        with self._lock:
            self._closed = True
        self._wake.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5)

    def _work(self, width: int, height: int) -> None:
        try:
            renderer = Camera(self._model, width=width, height=height, camera=self.camera)
            renderer.render(self._state)  # the first frame costs several (GL set-up): pay it now
        except Exception as exc:  # RenderingUnavailable, or a bad camera or size: raised in __init__
            self._failure = exc
            self._ready.set()
            return
        self._ready.set()
        try:
            while True:
                self._wake.wait()
                self._wake.clear()
                if self._closed:
                    return
                frame = renderer.render(self._state)
                with self._lock:
                    self._frame, self._busy = frame, False
        finally:
            renderer.close()


class InlineRender:
    """The same interface drawing at once, in the caller's thread: for a loop on simulated time,
    where a frame's cost stalls nothing and the run must be the same every time."""

    def __init__(self, model: mujoco.MjModel, width: int, height: int, camera: str):
        self.camera = camera
        self._renderer = Camera(model, width=width, height=height, camera=camera)
        self._renderer.render(mujoco.MjData(model))  # GL set-up before the loop runs
        self._frame: np.ndarray | None = None

    def submit(self, data: mujoco.MjData) -> bool:
        self._frame = self._renderer.render(data)
        return True

    def take(self) -> np.ndarray | None:
        frame, self._frame = self._frame, None
        return frame

    def close(self) -> None:
        self._renderer.close()
