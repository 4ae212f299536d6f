"""The shared world of a system file: both arms in one MjData, touching one block."""

import numpy as np
import pytest

from manipla.sim import FORCE, POSITION, TaskFrameCommand, World, WorldSpecError, wrist_wrench

from .conftest import DOWN

# Two arms 1.6 m apart facing each other; with the tool down each tool point is
# 0.67 m in front of its base (x = 0.67 and x = 0.93), 5 cm above the block's top.
CELL = {
    "arms": [
        {"name": "left", "q0_rad": DOWN["irp6_5dof"].tolist()},
        {"name": "right", "base_m": [1.6, 0, 0], "yaw_deg": 180, "q0_rad": DOWN["irp6_5dof"].tolist()},
    ],
    "blocks": [{"name": "block", "centre_m": [0.8, 0.0, 0.755], "half_extents_m": [0.2, 0.15, 0.1]}],
}


def touching(world, arm, body):
    """Whether any contact joins a body of ``arm`` with ``body``."""
    model, data = world.scene.model, world.scene.data
    prefix = f"{arm}/"
    for contact in data.contact[: data.ncon]:
        owners = {model.geom_bodyid[contact.geom1], model.geom_bodyid[contact.geom2]}
        names = {model.body(b).name for b in owners}
        if body in names and any(n.startswith(prefix) for n in names):
            return True
    return False


def test_both_arms_push_one_block_and_both_sensors_read_it():
    world = World.from_spec(CELL)
    assert set(world.drivers) == {"left", "right"} and world.scene.model.nu == 10  # one model, both arms
    world.step(0.1)
    for driver in world.drivers.values():
        pose = driver.state().tool_pose
        driver.task(
            TaskFrameCommand(
                frame=pose,
                selection=(POSITION,) * 2 + (FORCE,) + (POSITION,) * 3,
                target_pose=pose,
                target_wrench=[0, 0, 20.0, 0, 0, 0],
            )
        )
    world.step(1.5)
    scene = world.scene
    for arm in ("left", "right"):
        assert touching(world, arm, "block"), f"{arm} does not touch the block"
        reading = wrist_wrench(scene.model, scene.data, scene.arm(arm))
        assert abs(reading[2] - 20.0) < 0.5
    # 45 cm apart over the same block: the two pushes press one body, seen by both sensors at one instant.
    tools = [world.driver(a).state().tool_pose[:3, 3] for a in ("left", "right")]
    assert 0.2 < np.linalg.norm(tools[0] - tools[1]) < 0.3


def test_a_process_share_keeps_only_its_arms():
    world = World.from_spec(CELL, arms=["right"])
    assert list(world.drivers) == ["right"]
    with pytest.raises(ValueError, match="no arm 'left' in this world"):
        world.driver("left")


@pytest.mark.parametrize(
    "change, message",
    [
        ({"arms": []}, r"world\.arms: no arm to simulate"),
        (
            {"blocks": [{"name": "b", "centre_m": [0, 0], "half_extents_m": [1, 1, 1]}]},
            r"world\.blocks\[0\]\.centre_m: expected a list of 3",
        ),
        (
            {"blocks": [{"name": "b", "centre_m": [0, 0, 0], "half_extents_m": [1, 1, 1], "mass_kg": 1}]},
            r"world\.blocks\[0\]\.mass_kg: a block is fixed",
        ),
        (
            {"objects": [{"name": "o", "centre_m": [0, 0, 0], "half_extents_m": [1, 1, 1]}]},
            r"world\.objects\[0\]: an object needs a mass",
        ),
        ({"arms": [{"name": "a", "colour": "red"}]}, r"world\.arms\[0\]: unknown field\(s\) \['colour'\]"),
        ({"lights": []}, r"world: unknown field\(s\) \['lights'\]"),
        ({"arms": [{"name": "a", "yaw_deg": "north"}]}, r"world\.arms\[0\]\.yaw_deg: 'north' is not of type 'number'"),
        (
            {"blocks": [{"name": "b", "centre_m": [0, 0, 0], "half_extents_m": [1, 1, 1], "centre": [0, 0, 0]}]},
            r"world\.blocks\[0\]\.centre: give 'centre_m' or its deprecated name 'centre', not both",
        ),
    ],
)
def test_bad_world_sections_say_what_is_wrong(change, message):
    with pytest.raises(WorldSpecError, match=message):
        World.from_spec({**CELL, **change})


def test_the_names_before_the_units_were_in_them_still_build_the_same_world(caplog):
    """A world section written with the old names (base, yaw, q0, centre, half_extents) builds the
    same world, and one warning lists the names to change."""
    old = {
        "arms": [
            {"name": "left", "q0": DOWN["irp6_5dof"].tolist()},
            {"name": "right", "base": [1.6, 0, 0], "yaw": 180, "q0": DOWN["irp6_5dof"].tolist()},
        ],
        "blocks": [{"name": "block", "centre": [0.8, 0.0, 0.755], "half_extents": [0.2, 0.15, 0.1]}],
    }
    with caplog.at_level("WARNING", logger="manipla.inputs"):
        then = World.from_spec(old)
    (record,) = [r for r in caplog.records if r.name == "manipla.inputs.formats"]
    assert (
        "world.arms[1].yaw -> yaw_deg" in record.getMessage()
        and "world.blocks[0].centre -> centre_m" in record.getMessage()
    )
    now = World.from_spec(CELL)
    for arm in ("left", "right"):
        assert np.allclose(then.driver(arm).state().tool_pose, now.driver(arm).state().tool_pose)
