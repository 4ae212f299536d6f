"""The viewer's tests: a real headless Chromium (the Debian package) opens the viewer's page.

`make setup` installs Chromium when it is missing; a test session that
still finds none installs it here once (apt-get, as root), and skips the
browser tests, saying why, only where that is impossible.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from .browser import find_chromium

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PLAN = EXAMPLES / "rubik" / "plan_short.json"
FIXTURE_PLAN = EXAMPLES / "fixture" / "drilling_plan.json"
CHAIN_TRAJECTORY = EXAMPLES / "chain" / "beam_over_box_trajectory.json"


@pytest.fixture(scope="session")
def chromium() -> str:
    path = find_chromium()
    if path is None:
        if os.geteuid() != 0 or shutil.which("apt-get") is None:
            pytest.skip(
                "Chromium is not installed and apt-get cannot install it here (not root, or no apt); "
                "install the Debian package 'chromium' (make setup does, as root)"
            )
        env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
        for command in (["apt-get", "update", "-qq"], ["apt-get", "install", "-y", "-qq", "chromium"]):
            done = subprocess.run(command, env=env, capture_output=True, text=True)
            if done.returncode != 0:
                pytest.skip(f"Chromium is not installed and '{' '.join(command)}' failed: {done.stderr[-500:]}")
        path = find_chromium()
        if path is None:
            pytest.skip("apt-get installed 'chromium' but no chromium executable was found")
    return path


@pytest.fixture(scope="session")
def rubik_viewer(tables_dir):
    """The viewer of the shipped short plan (R U F D), shared by the tests."""
    from manipla.view import open_viewer

    viewer = open_viewer(PLAN, port=0)
    yield viewer
    viewer.close()
