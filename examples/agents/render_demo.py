"""Pictures of the demo for docs/agents.md, taken by the demo's own camera VSP.

    .venv/bin/python examples/agents/render_demo.py [OUT_DIR]

Runs examples/agents/dual_arm_push.yaml in-process with the camera VSP at
320×240 and 10 frames a second, collects the Image messages it publishes,
and writes agents-demo.gif (every frame) and agents-strip.png (four frames
side by side: start, reach, push, held).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image as Picture

from manipla.agents import decode
from manipla.agents.launcher import build_system, load_system

SYSTEM = Path(__file__).with_name("dual_arm_push.yaml")


def frames() -> list[tuple[float, np.ndarray]]:
    data = load_system(SYSTEM)
    camera = next(a for a in data["agents"] if a["name"] == "camera")
    camera["args"].update(width=320, height=240)
    camera["period"] = 0.1
    system = build_system(data)
    out = []

    def keep(raw: bytes) -> None:
        envelope, image = decode(raw)
        out.append((envelope.stamp, np.frombuffer(image.data, np.uint8).reshape(image.height, image.width, 3)))

    system.bus.subscribe("camera/image", keep)
    system.start()
    system.run(3.0, until=lambda s: s.agents["ui"].current is None)
    system.run(0.3)  # a last look at the held push
    system.stop()
    if not out:
        raise SystemExit("the camera VSP published no frames (no offscreen rendering here?)")
    return out


def main() -> None:
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[2] / "docs" / "img"
    shots = frames()
    pictures = [Picture.fromarray(pixels) for _, pixels in shots]
    gif = target / "agents-demo.gif"
    pictures[0].save(gif, save_all=True, append_images=pictures[1:], duration=100, loop=0, optimize=True)
    times = np.array([t for t, _ in shots])
    chosen = [int(np.abs(times - t).argmin()) for t in (0.0, 0.8, 1.0, 1.4)]  # start, reached, pushing, held
    strip = np.concatenate([shots[i][1] for i in chosen], axis=1)
    Picture.fromarray(strip).save(target / "agents-strip.png", optimize=True)
    print(f"{len(shots)} frames → {gif} ({gif.stat().st_size // 1024} KiB), {target / 'agents-strip.png'}")


if __name__ == "__main__":
    main()
