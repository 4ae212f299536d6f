"""The core module: one cache-folder rule (the Rust core's too), every error a ManiplaError, and the
packages' notes shown by the command line through logging."""

import importlib
import inspect
import logging
import pkgutil

import pytest

import manipla
from manipla import _cube
from manipla.core import InputError, ManiplaError, cache_folder, log_to_stderr


@pytest.mark.parametrize("env", [{"MANIPLA_CACHE": "/x/tables"}, {"XDG_CACHE_HOME": "/y"}, {}])
def test_the_cache_folder_rule_is_the_rust_cores(monkeypatch, tmp_path, env):
    monkeypatch.delenv("MANIPLA_CACHE", raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    assert str(cache_folder()) == _cube.default_cache_dir()
    assert cache_folder(tmp_path / "given") == tmp_path / "given"


def _modules():
    for info in pkgutil.walk_packages(manipla.__path__, "manipla."):
        if info.name.endswith("__main__"):
            continue
        yield importlib.import_module(info.name)


def test_every_error_manipla_defines_is_a_maniplaerror():
    """A program using several packages catches them all with one class; input errors are ValueErrors."""
    defined = {
        obj
        for module in _modules()
        for _, obj in inspect.getmembers(module, inspect.isclass)
        if issubclass(obj, Exception) and obj.__module__.startswith("manipla.") and not obj.__name__.startswith("_")
    }  # (private ones never leave their module)
    assert len(defined) > 20
    assert [e.__qualname__ for e in defined if not issubclass(e, ManiplaError)] == []
    assert all(issubclass(e, ValueError) for e in defined if issubclass(e, InputError))


def test_the_command_line_shows_the_packages_notes_on_stderr(capsys, monkeypatch):
    logger = logging.getLogger("manipla")
    saved = (list(logger.handlers), logger.level)
    monkeypatch.setattr(logging.getLogger(), "handlers", [])  # (pytest's own capture handlers)
    try:
        logger.handlers.clear()
        log_to_stderr()
        logging.getLogger("manipla.chain.compiled").info("compiling")
        assert capsys.readouterr().err == "manipla: compiling\n"
        log_to_stderr()  # once only: a second call adds no second handler
        logging.getLogger("manipla.x").info("once")
        assert capsys.readouterr().err == "manipla: once\n"
    finally:
        logger.handlers[:], logger.level = saved


def test_every_status_family_says_which_of_its_statuses_succeed():
    """One result convention: each family's status enum derives from core.Status and has `.ok`; a status
    is its string (compares, prints and goes to JSON as it)."""
    import json

    from manipla.core import Status

    families = {
        obj
        for module in _modules()
        for _, obj in inspect.getmembers(module, inspect.isclass)
        if issubclass(obj, Status) and obj is not Status
    }
    names = {f.__qualname__ for f in families}
    assert {"SolveStatus", "ChainStatus", "RubikStatus", "FixtureStatus", "RunStatus", "PlanStatus"} <= names
    for family in families:
        oks = {member for member in family if member.ok}
        assert oks and oks != set(family), family  # something succeeds, and something does not
        for member in family:
            assert member == member.value and str(member) == member.value and f"{member}" == member.value
            assert json.loads(json.dumps({"s": member})) == {"s": member.value}


def test_the_statuses_that_succeed():
    from manipla.chain.planner import ChainStatus
    from manipla.cube import SolveStatus
    from manipla.fixture.system import FixtureStatus
    from manipla.rubik.planner import RubikStatus

    assert {s for s in SolveStatus if s.ok} == {SolveStatus.TARGET_MET, SolveStatus.OPTIMAL}
    assert {s for s in ChainStatus if s.ok} == {ChainStatus.SUCCESS}
    assert {s for s in RubikStatus if s.ok} == {RubikStatus.SUCCESS, RubikStatus.SOLVED_ALREADY}
    assert {s for s in FixtureStatus if s.ok} == {FixtureStatus.COMPLETE}
