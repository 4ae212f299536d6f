"""Scenes shared by the closed-chain tests (loaded once per session)."""

from pathlib import Path

import pytest

from manipla.chain import load_scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "chain"


@pytest.fixture(scope="session")
def box_scene():
    return load_scene(EXAMPLES / "beam_over_box.yaml")


@pytest.fixture(scope="session")
def scene_file():
    return lambda name: EXAMPLES / f"{name}.yaml"
