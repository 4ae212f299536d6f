"""The cell in MuJoCo, built from the planner's cell file: arms at home, the scrambled cube on its stand."""

import numpy as np

from manipla.cube import Cube
from manipla.rubik.cell import load_cell
from manipla.rubik.execute.world import CellWorld


def test_the_cell_world_holds_the_scrambled_cube_on_its_stand():
    cell = load_cell()
    scramble = Cube.from_moves("R U F' D2 L B'")
    world = CellWorld.build(cell, scramble.facelets)
    assert world.read_cube().facelets == scramble.facelets
    for _ in range(250):
        world.step(0.002)
    reading = world.read_cube()
    assert reading.facelets == scramble.facelets and reading.aligned
    table_top = cell.table_centre[2] + cell.table_half[2]
    centre = world.cube_pose()[:3, 3]
    assert abs(centre[2] - (table_top + cell.cube_size / 2)) < 1e-3  # resting on the table
    assert np.linalg.norm(centre[:2] - cell.stand[:2]) < 1e-3
    for driver, arm in zip(world.drivers, cell.arms):
        assert np.abs(driver.joints()[0] - arm.home).max() < 1e-3  # the arms hold home
    for gripper in world.grippers:
        assert not gripper.read(world.scene.data).closed_on_nothing
