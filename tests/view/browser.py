"""Helpers of the viewer's tests: headless Chromium on the viewer's page, and camera geometry."""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    # WebGL without a GPU: Chromium's software renderer, which it no longer falls back to unasked
    "--enable-unsafe-swiftshader",
    "--window-size=800,600",
]


def find_chromium() -> str | None:
    return shutil.which("chromium") or next((p for p in ("/usr/bin/chromium",) if os.access(p, os.X_OK)), None)


@contextlib.contextmanager
def browser(chromium: str, viewer, tmp_path: Path, timeout: float = 60.0):
    """Headless Chromium showing the viewer's page; yields viser's handle of that browser."""
    before = set(viewer.server.get_clients())
    process = subprocess.Popen(
        [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'chromium'}", viewer.url],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + timeout
        while not (set(viewer.server.get_clients()) - before):
            if process.poll() is not None:
                raise AssertionError(f"Chromium exited ({process.returncode}) before the page connected")
            if time.monotonic() > deadline:
                raise AssertionError(f"the page did not connect within {timeout:.0f} s")
            time.sleep(0.05)
        client_id = min(set(viewer.server.get_clients()) - before)
        yield viewer.server.get_clients()[client_id]
    finally:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def look_at(position, target) -> tuple[np.ndarray, np.ndarray]:
    """(wxyz, position) of a camera at `position` looking at `target`, z up (viser's cameras: x right,
    y down, z along the line of sight)."""
    position, target = np.asarray(position, float), np.asarray(target, float)
    forward = (target - position) / np.linalg.norm(target - position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    x, y, z, w = Rotation.from_matrix(np.column_stack([right, down, forward])).as_quat()
    return np.array([w, x, y, z]), position


def project(points, wxyz, position, fov: float, height: int, width: int) -> np.ndarray:
    """Pixel (column, row) of world points seen by that camera (vertical field of view `fov`)."""
    w, x, y, z = wxyz
    R = Rotation.from_quat([x, y, z, w]).as_matrix()
    local = (np.asarray(points, float) - position) @ R
    f = height / 2 / np.tan(fov / 2)
    return np.column_stack([width / 2 + f * local[:, 0] / local[:, 2], height / 2 + f * local[:, 1] / local[:, 2]])
