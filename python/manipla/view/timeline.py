"""The viewer's shared controls: a time slider, play/pause, speed, previous/next step, and a panel
with the current step's name and numbers.

A scene gives the steps (name, start, end, a few lines of numbers) and a
`show(t)` that poses everything at time t; the timeline calls it whenever
the time changes — the slider dragged in a browser, set by a program
(`timeline.slider.value = t`), or advanced while playing.
"""

from __future__ import annotations

import bisect
import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

SPEEDS = ("0.25", "0.5", "1", "2", "4", "8")
FRAME_S = 1 / 25  # playback's frame period (wall clock)


@dataclass(frozen=True)
class Step:
    """One entry of the timeline: shown while start <= t < end (the last one also at its end)."""

    name: str
    start: float
    end: float
    details: str = ""  # markdown: the step's numbers


class Timeline:
    def __init__(
        self,
        server,
        title: str,
        steps: Sequence[Step],
        show: Callable[[float], str | None],
        duration: float | None = None,
        resolution: float = 0.01,
    ):
        if not steps:
            raise ValueError("a timeline needs at least one step")
        self.server, self.steps, self._show = server, list(steps), show
        end = max(duration if duration is not None else 0.0, max(s.end for s in steps))
        self.duration = math.ceil(end / resolution - 1e-9) * resolution  # the slider's last mark is the end
        self._starts = [s.start for s in self.steps]
        self._lock = threading.Lock()
        self._playing = False
        self._stop = threading.Event()
        gui = server.gui
        gui.add_markdown(f"**{title}**")
        self.slider = gui.add_slider(
            "time (s)", min=0.0, max=max(self.duration, resolution), step=resolution, initial_value=0.0
        )
        self.play = gui.add_button("Play", icon=None)
        self.speed = gui.add_dropdown("speed (×)", SPEEDS, initial_value="1")
        previous, following = gui.add_button("Previous step"), gui.add_button("Next step")
        self.panel = gui.add_markdown("")
        self.slider.on_update(lambda _: self.show(self.slider.value))
        self.play.on_click(lambda _: self.toggle())
        previous.on_click(lambda _: self.jump(-1))
        following.on_click(lambda _: self.jump(+1))
        self._thread = threading.Thread(target=self._run, name="viewer-playback", daemon=True)
        self._thread.start()
        self.show(0.0)

    def index_at(self, t: float) -> int:
        """The step shown at time t: the last one started by then."""
        return max(0, bisect.bisect_right(self._starts, t) - 1)

    def show(self, t: float) -> None:
        t = min(max(float(t), 0.0), self.duration)
        with self._lock:
            extra = self._show(t)
            i = self.index_at(t)
            step = self.steps[i]
            lines = [
                f"**{t:.2f} s** of {self.duration:.2f} s — step {i + 1} of {len(self.steps)}",
                f"### {step.name}",
                f"{step.start:.2f} – {step.end:.2f} s",
            ]
            if step.details:
                lines.append(step.details)
            if extra:
                lines.append(extra)
            self.panel.content = "\n\n".join(lines)

    def toggle(self) -> None:
        self._playing = not self._playing
        if self._playing and self.slider.value >= self.duration:
            self.slider.value = 0.0
        self.play.label = "Pause" if self._playing else "Play"

    def jump(self, direction: int) -> None:
        i = self.index_at(self.slider.value) + direction
        if 0 <= i < len(self.steps):
            self.slider.value = self.steps[i].start

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)

    def _run(self) -> None:
        last = time.monotonic()
        while not self._stop.wait(FRAME_S):
            now = time.monotonic()
            if self._playing:
                t = self.slider.value + (now - last) * float(self.speed.value)
                if t >= self.duration:
                    t, self._playing = self.duration, False
                    self.play.label = "Play"
                self.slider.value = t
            last = now
