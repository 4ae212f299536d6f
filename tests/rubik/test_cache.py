from collections import OrderedDict

import yaml

from manipla.rubik.cache import _read, fingerprint
from manipla.rubik.cell import SHIPPED, cell_from_dict
from manipla.rubik.costs import CostModel


def test_the_fingerprint_follows_what_the_graph_depends_on(cell):
    base = fingerprint(cell, CostModel())
    assert fingerprint(cell, CostModel()) == base
    assert fingerprint(cell, CostModel(speed=0.4)) != base
    data = yaml.safe_load(SHIPPED.read_text())
    data["cube"]["size_m"] = 0.056
    assert fingerprint(cell_from_dict(data), CostModel()) != base
    data = yaml.safe_load(SHIPPED.read_text())
    data["camera"]["xyz_m"] = [0, 0, 3]  # the camera does not change the graph
    assert fingerprint(cell_from_dict(data), CostModel()) == base


def test_equal_cells_share_one_graph_in_memory_and_only_a_few_graphs_are_kept(cell, graph, monkeypatch):
    """The graphs in memory are keyed by what they are built from (the fingerprint), not by the Cell
    object: the cell file read again, or the cube on another stand, gets the graph already built; the
    least recently used graph goes once more than GRAPHS_KEPT are held."""
    from manipla.rubik import planner
    from manipla.rubik.cell import load_cell

    g, sequencer = graph
    assert planner.cell_graph(load_cell(), CostModel()) == (g, sequencer)
    assert planner.cell_graph(cell.with_stand([0.1, -0.6, 0.53]), CostModel())[0] is g

    monkeypatch.setattr(planner, "_GRAPHS", OrderedDict())
    built = []
    monkeypatch.setattr(planner, "load_graph", lambda cell, costs, *_: (built.append(costs) or costs, False))
    monkeypatch.setattr(planner, "Sequencer", lambda graph: None)
    models = [CostModel(speed=0.3 + 0.01 * i) for i in range(planner.GRAPHS_KEPT + 1)]
    for costs in models:
        assert planner.cell_graph(cell, costs) == (costs, None)
    assert planner.cell_graph(cell, models[-1]) == (models[-1], None) and len(built) == len(models)
    assert len(planner._GRAPHS) == planner.GRAPHS_KEPT
    planner.cell_graph(cell, models[0])  # the oldest was let go: built again
    assert built[-1] == models[0] and len(built) == len(models) + 1


def test_a_damaged_cache_file_is_not_used(cell, graph, tmp_path):
    g, _ = graph
    from manipla.cube.tables import cache_dir

    name = fingerprint(cell, CostModel())
    source = cache_dir() / "rubik" / f"{name}.npz"
    copy = tmp_path / f"{name}.npz"
    data = bytearray(source.read_bytes())
    copy.with_suffix(".sha256").write_text(source.with_suffix(".sha256").read_text())
    copy.write_bytes(bytes(data))
    assert len(_read(copy, cell, CostModel()).edges) == len(g.edges)
    data[len(data) // 2] ^= 0xFF
    copy.write_bytes(bytes(data))
    assert _read(copy, cell, CostModel()) is None
    copy.unlink()
    assert _read(copy, cell, CostModel()) is None
