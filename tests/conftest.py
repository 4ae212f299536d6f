
import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("manipla", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("manipla")


@pytest.fixture(scope="session")
def tables_dir():
    """The shared table cache (built once, then reused by every test)."""
    from manipla.cube import tables

    return tables.load(progress=False)


SOLVED = "UUUUUUUUURRRRRRRRRFFFFFFFFFDDDDDDDDDLLLLLLLLLBBBBBBBBB"
