"""Shared fixtures, and which tests run on the wall clock.

`make test` runs the suite in two passes: every test not marked
`wall_clock` on two workers (pytest-xdist), then the `wall_clock` ones
alone. Those run agents in processes or threads against real deadlines
(heartbeats, liveliness, a peer's start-up time, a live viewer's feed), so
a test beside them on a two-core machine could make a deadline pass that
the system meets when it has the machine; in-process runs are lock-stepped
with simulated time and do not care.
"""

from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

# The repository, and its examples: tests find files from here, not from the working directory, so that
# pytest may start in any folder.
REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples"

# Test modules whose every test runs on the wall clock (one test elsewhere may carry the mark itself).
WALL_CLOCK_MODULES = (
    "agents/test_zenoh",
    "agents/test_tls.py",
    "agents/test_exposure.py",
    "agents/test_faults.py",
    "agents/test_partition.py",
    "agents/test_launcher_death.py",
    "agents/test_realtime_priority.py",
    "agents/test_settings.py",
    "agents/test_certs.py",
    "view/test_live.py",
    "fixture/execute/test_zenoh.py",
)

settings.register_profile("manipla", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("manipla")


@pytest.fixture(scope="session")
def tables_dir():
    """The shared table cache (built once, then reused by every test)."""
    from manipla.cube import tables

    return tables.load(progress=False)


SOLVED = "UUUUUUUUURRRRRRRRRFFFFFFFFFDDDDDDDDDLLLLLLLLLBBBBBBBBB"


def pytest_collection_modifyitems(config, items):
    here = Path(__file__).parent
    for item in items:
        where = Path(item.fspath).relative_to(here).as_posix()
        if any(where.startswith(prefix) for prefix in WALL_CLOCK_MODULES):
            item.add_marker(pytest.mark.wall_clock)
