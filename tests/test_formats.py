"""The input file formats' shared conventions: a JSON Schema each (the docs' copy is the code's),
every shipped example valid against it, the names before the units were in them still read (with a
warning, to the same result), and every bad file reported as `error: <dotted.field>: <reason>`."""

import json
import logging

import jsonschema
import numpy as np
import pytest
import yaml

from manipla import schemas
from manipla.cli import main
from manipla.inputs.formats import Alias, field_name, rename_aliases

from tests.conftest import EXAMPLES, REPO

DOCS = REPO / "docs" / "schemas"
CELLS = REPO / "python" / "manipla" / "rubik" / "cells"
WARNED = "manipla.inputs.formats"


def _examples(name: str) -> list:
    """The shipped files of format `name`: (label, document)."""
    if name == "chain-scene":
        files = sorted((EXAMPLES / "chain").glob("*.yaml"))
        trajectories = sorted((EXAMPLES / "chain").glob("*_trajectory.json"))
        return [(f.name, yaml.safe_load(f.read_text())) for f in files] + [
            (f"{f.name} (its scene)", json.loads(f.read_text())["scene"]) for f in trajectories
        ]
    folder = {"rubik-cell": CELLS, "agents-system": EXAMPLES / "agents", "fixture-workpiece": EXAMPLES / "fixture"}
    return [(f.name, yaml.safe_load(f.read_text())) for f in sorted(folder[name].glob("*.yaml"))]


def _old_names(data, aliases):
    """`data` written with the deprecated names (every alias undone), as a file from before."""
    logger = logging.getLogger(WARNED)
    was, logger.disabled = logger.disabled, True
    try:
        return rename_aliases(data, [Alias(a.place, a.new, a.old) for a in aliases], ValueError)
    finally:
        logger.disabled = was


def _warning(caplog) -> str:
    (record,) = [r for r in caplog.records if r.name == WARNED]
    assert record.levelno == logging.WARNING
    return record.getMessage()


@pytest.mark.parametrize("name", list(schemas.FORMATS))
def test_the_docs_copy_of_each_schema_is_the_one_the_code_uses(name):
    """docs/schemas/ is written by `manipla schema --write docs/schemas`; rerun it when a schema changes."""
    assert (DOCS / f"{name}.schema.json").read_text(encoding="utf-8") == schemas.text(name)


def test_docs_has_no_schema_of_a_format_that_is_gone():
    assert sorted(p.name for p in DOCS.glob("*.schema.json")) == sorted(f"{n}.schema.json" for n in schemas.FORMATS)


@pytest.mark.parametrize("name", list(schemas.FORMATS))
def test_each_schema_is_a_draft_2020_12_schema_and_every_shipped_example_is_valid(name):
    schema = schemas.schema(name)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(schema)
    shipped = _examples(name)
    assert shipped
    for label, document in shipped:
        errors = list(jsonschema.Draft202012Validator(schema).iter_errors(document))
        assert not errors, f"{label}: {field_name(list(errors[0].absolute_path))}: {errors[0].message}"


def test_the_fixture_schema_is_the_packages_own():
    from manipla.fixture.schema import WORKPIECE_SCHEMA

    document = schemas.schema("fixture-workpiece")
    assert {k: v for k, v in document.items() if k not in ("$schema", "title", "description")} == WORKPIECE_SCHEMA


def test_the_schema_command_prints_valid_json_and_lists_the_formats(capsys):
    assert main(["schema", "rubik-cell"]) == 0
    assert json.loads(capsys.readouterr().out) == schemas.schema("rubik-cell")
    assert main(["schema"]) == 0
    assert [line.split()[0] for line in capsys.readouterr().out.splitlines()] == list(schemas.FORMATS)


def test_the_schema_command_writes_every_schema(tmp_path, capsys):
    assert main(["schema", "--write", str(tmp_path / "schemas")]) == 0
    for name in schemas.FORMATS:
        assert (tmp_path / "schemas" / f"{name}.schema.json").read_text() == schemas.text(name)


# --- the names before the units were in them ------------------------------------------------------


def test_a_chain_scene_with_the_old_names_loads_the_same_with_a_warning(tmp_path, caplog):
    from manipla.chain import load_scene
    from manipla.chain.scene import ALIASES

    new = EXAMPLES / "chain" / "beam_over_box.yaml"
    old = tmp_path / "old.yaml"
    old.write_text(yaml.safe_dump(_old_names(yaml.safe_load(new.read_text()), ALIASES)))
    assert "xyz" in old.read_text() and "xyz_m" not in old.read_text()
    problem, options, data = load_scene(new)
    assert not [r for r in caplog.records if r.name == WARNED]
    then, options_then, data_then = load_scene(old)
    message = _warning(caplog)
    assert message.startswith("old.yaml uses deprecated field names")
    assert "arms[0].base.xyz -> xyz_m" in message and "start.q -> q_rad" in message and "margin -> margin_m" in message
    assert data_then == data and options_then == options
    assert np.array_equal(then.q_start, problem.q_start) and np.array_equal(then.q_goal, problem.q_goal)
    m, m_then = problem.mechanism, then.mechanism
    assert m_then.n_spheres == m.n_spheres and len(m_then.obstacles) == len(m.obstacles)
    assert np.allclose(m_then.object_pose(then.q_goal), m.object_pose(problem.q_goal))


def test_a_rubik_cell_with_the_old_names_loads_the_same_with_a_warning(tmp_path, caplog):
    import dataclasses

    from manipla.rubik.cell import ALIASES, SHIPPED, load_cell

    old = tmp_path / "old.yaml"
    old.write_text(yaml.safe_dump(_old_names(yaml.safe_load(SHIPPED.read_text()), ALIASES)))
    cell = load_cell(SHIPPED)
    assert not [r for r in caplog.records if r.name == WARNED]
    then = load_cell(old)
    message = _warning(caplog)
    assert "cube.size -> size_m" in message and "gripper.jaw_width -> jaw_width_m" in message
    assert then.source == cell.source and then.gripper == cell.gripper
    for f in dataclasses.fields(cell):
        if f.name not in ("arms", "source", "gripper"):
            assert np.array_equal(getattr(then, f.name), getattr(cell, f.name)), f.name
    for a, b in zip(then.arms, cell.arms):
        assert np.array_equal(a.base, b.base) and np.array_equal(a.home, b.home)


@pytest.mark.parametrize("example", ["dual_arm_push.yaml", "supervised_arm.yaml"])
def test_a_system_file_with_the_old_names_loads_the_same_with_a_warning(tmp_path, caplog, example):
    from manipla.agents.launcher import load_system
    from manipla.agents.systemfile import ALIASES

    new = EXAMPLES / "agents" / example
    old = tmp_path / "old.yaml"
    old.write_text(yaml.safe_dump(_old_names(yaml.safe_load(new.read_text()), ALIASES), sort_keys=False))
    assert "period:" in old.read_text() and "period_s" not in old.read_text()
    data = load_system(new)
    assert not [r for r in caplog.records if r.name == WARNED]
    assert load_system(old) == data
    message = _warning(caplog)
    assert "cycle -> cycle_s" in message and "agents[0].period -> period_s" in message
    if "world" in data:
        assert "world.arms[0].yaw -> yaw_deg" in message and "world.camera.eye -> eye_m" in message


@pytest.mark.parametrize(
    "loader, text",
    [
        ("chain", "arms: []\nstart: {q: [0]}\ngoal: {q_rad: [0]}\n"),
        ("rubik", "clearance: 0.01\nclearance_m: 0.01\n"),
        ("agents", "cycle: 0.001\ncycle_s: 0.001\nagents: []\n"),
    ],
)
def test_an_old_name_beside_its_new_one_is_an_error(tmp_path, loader, text):
    from manipla.agents.launcher import load_system
    from manipla.chain import load_scene
    from manipla.core import InputError
    from manipla.rubik.cell import load_cell

    path = tmp_path / "both.yaml"
    path.write_text(text.replace("{q: [0]}", "{q: [0], q_rad: [0]}"))
    load = {"chain": load_scene, "rubik": load_cell, "agents": load_system}[loader]
    with pytest.raises(InputError, match=r"^[a-z_.\[\]0-9]+: give '\w+' or its deprecated name '\w+', not both$"):
        load(path)


# --- one error style ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "argv, text, says",
    [
        (
            ["chain", "plan"],
            "arms: [{robot: irp6_5dof, grasp: {xyz_m: [0, 0]}}, {robot: irp6_5dof, grasp: {}}]\nstart: {}\ngoal: {}\n",
            r"arms[0].grasp.xyz_m: [0, 0] is too short",
        ),
        (["chain", "plan"], "arms: [\n", "bad.yaml:2:1: not valid YAML/JSON"),
        (
            ["rubik", "plan", "--scramble", "R", "--cell"],
            (CELLS / "irp6_dual.yaml").read_text().replace("size_m: 0.057", "size_m: huge"),
            "cube.size_m: 'huge' is not of type 'number'",
        ),
        (
            ["agents", "run"],
            "agents: [{name: a, role: ECP, kernel: 'm:f', period_s: -1}]\n",
            "agents[0].period_s: must be a positive number of seconds, got -1",
        ),
        (
            ["agents", "run"],
            "agents: [{name: a, role: ECP, kernel: 'm:f'}]\nworld: {arms: [{name: a, yaw_deg: north}]}\n",
            "world.arms[0].yaw_deg: 'north' is not of type 'number'",
        ),
    ],
)
def test_a_bad_file_of_each_format_is_error_field_reason_with_exit_status_2(tmp_path, capsys, argv, text, says):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    assert main([*argv, str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == f"error: {says}" or err[-1].startswith(f"error: {says}"), err
