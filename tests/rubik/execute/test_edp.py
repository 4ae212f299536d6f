"""The cell EDP: a re-grasp's tool shift is carried out in the tool frame, and one too long is refused."""

import numpy as np

from manipla.agents import Agent, Role, System, encode
from manipla.agents.messages import ToolShift
from manipla.rubik.execute.edp import MAX_SHIFT, cell_edp
from manipla.rubik.execute.world import CellWorld


def _tool(world, arm: int) -> np.ndarray:
    data, site = world.scene.data, world.scene.arm(world.cell.arms[arm].name).tool_site
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = data.site_xmat[site].reshape(3, 3), data.site_xpos[site]
    return pose


def test_a_tool_shift_moves_the_tool_along_its_own_axes_and_one_too_long_is_refused(cell):
    world = CellWorld.build(cell)
    edp = Agent("edp", Role.EDP, cell_edp("edp", 0, world), period=0.002)
    system = System([edp], cycle=0.002, worlds=[world])
    system.start()
    system.run(0.2)
    start = _tool(world, 0)
    seq = iter(range(1, 100))
    for shift in ([0.0, 0.0, 2 * MAX_SHIFT], [0.0, np.nan, 0.0], [0.001, 0.0]):  # too long, NaN, wrong shape
        system.bus.publish("edp/shift", encode("ecp", "edp/shift", next(seq), system.now, ToolShift(shift)))
        system.run(0.3)
        assert np.linalg.norm(_tool(world, 0)[:3, 3] - start[:3, 3]) < 2e-4  # refused: it holds
    shift = np.array([0.0, 0.0, 0.003])  # 3 mm along the approach
    system.bus.publish("edp/shift", encode("ecp", "edp/shift", next(seq), system.now, ToolShift(shift.tolist())))
    system.run(0.5)
    moved = start[:3, :3].T @ (_tool(world, 0)[:3, 3] - start[:3, 3])  # in the tool's axes
    assert np.abs(moved - shift).max() < 2e-4
    notes = [e["text"] for e in system.log.of_kind("note")]
    assert sum("tool shift refused" in n for n in notes) == 3
    system.stop()
