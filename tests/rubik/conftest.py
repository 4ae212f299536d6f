import pytest


@pytest.fixture(scope="session")
def cell():
    from manipla.rubik.cell import load_cell

    return load_cell()


@pytest.fixture(scope="session")
def graph(cell):
    """The shipped cell's grasp graph (from the user cache; built once)."""
    from manipla.rubik.costs import CostModel
    from manipla.rubik.planner import cell_graph

    return cell_graph(cell, CostModel())


@pytest.fixture(scope="session")
def plans(cell, graph, tables_dir):
    """Plans of a few random cubes, shared by the planner tests."""
    from manipla.cube import Cube
    from manipla.rubik.planner import plan_rubik

    return {seed: plan_rubik(Cube.random(seed), cell) for seed in (11, 12)}
