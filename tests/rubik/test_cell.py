import copy

import pytest
import yaml

from manipla.rubik.cell import SHIPPED, CellError, cell_from_dict, load_cell


def _data():
    return yaml.safe_load(SHIPPED.read_text())


def test_the_shipped_cell_loads_with_the_seeds_frames(cell):
    assert [a.name for a in cell.arms] == ["left", "right"]
    assert cell.cube_size == pytest.approx(0.057)
    assert cell.camera.shape == (4, 4)
    for arm in cell.arms:
        assert arm.robot.nq == 6 and arm.robot.within_limits(arm.home)


@pytest.mark.parametrize(
    "edit, where",
    [
        (lambda d: d.pop("cube"), r"\(top level\): 'cube' is a required property"),
        (lambda d: d["cube"].__setitem__("size_m", -1), r"cube\.size_m: -1 is less than the minimum"),
        (lambda d: d["arms"].pop(), r"arms: .* is too short"),
        (lambda d: d["arms"][0].__setitem__("robot", "no_such_robot"), r"arms\[0\]\.robot: 'no_such_robot'"),
        (lambda d: d["arms"][0].__setitem__("robot", "irp6_5dof"), r"arms\[0\]\.robot: the Rubik planner needs 6-DOF"),
        (lambda d: d["arms"][1].__setitem__("name", "left"), r"arms\[1\]\.name: both arms are named"),
        (lambda d: d["arms"][0].__setitem__("home_deg", [0, 0, 0, 0, 0, 0]), r"arms\[0\]\.home_deg: must be 6 angles"),
        (
            lambda d: d["gripper"].__setitem__("jaw_width_m", "wide"),
            r"gripper\.jaw_width_m: 'wide' is not of type 'number'",
        ),
        (
            lambda d: d["gripper"].__setitem__("solo_hold_layers", 3),
            r"gripper\.solo_hold_layers: 3 is greater than the maximum",
        ),
        (lambda d: d.__setitem__("colour", "red"), r"\(top level\): Additional properties .*'colour'"),
        (
            lambda d: d["cube"].__setitem__("layer_hold_torque_Nm", 0),
            r"cube\.layer_hold_torque_Nm: 0 is less than or equal",
        ),
        (lambda d: d["cube"].__setitem__("size_m", float("nan")), r"cube\.size_m: nan is not a finite number"),
        (lambda d: d["gripper"].__setitem__("tip_gap_m", float("inf")), r"gripper\.tip_gap_m: inf"),
        (lambda d: d["cube"].__setitem__("layer_hold_torque_Nm", "stiff"), r"cube\.layer_hold_torque_Nm: "),
        (lambda d: d["camera"].__setitem__("look_at_m", d["camera"]["xyz_m"]), r"camera\.look_at_m: coincides"),
    ],
)
def test_bad_cells_name_the_field(edit, where):
    data = copy.deepcopy(_data())
    edit(data)
    with pytest.raises(CellError, match=where):
        cell_from_dict(data)


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(CellError, match="not found"):
        load_cell(tmp_path / "none.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("arms: [\n")
    with pytest.raises(CellError, match="not valid YAML"):
        load_cell(bad)


@pytest.mark.parametrize(
    "edit, where",
    [
        (lambda d: d["gripper"].__setitem__("tip_gap_m", 0.03), r"gripper\.tip_gap_m: must be below"),
        (lambda d: d["gripper"].__setitem__("finger_length_m", 0.02), r"gripper\.finger_length_m: must exceed"),
        (lambda d: d["arms"][0].__setitem__("tool_frame", "no_such_frame"), r"arms\[0\]\.robot: .*no_such_frame"),
    ],
)
def test_gripper_geometry_and_tool_frames_are_checked(edit, where):
    data = copy.deepcopy(_data())
    edit(data)
    with pytest.raises(CellError, match=where):
        cell_from_dict(data)


def test_a_file_that_is_not_text_is_named(tmp_path):
    bad = tmp_path / "cell.yaml"
    bad.write_bytes(b"name: x\xff\xfe\n")
    with pytest.raises(CellError, match="cell.yaml: not a text file"):
        load_cell(bad)
