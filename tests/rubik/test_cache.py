
import yaml

from manipla.rubik.cache import _read, fingerprint
from manipla.rubik.cell import SHIPPED, cell_from_dict
from manipla.rubik.costs import CostModel


def test_the_fingerprint_follows_what_the_graph_depends_on(cell):
    base = fingerprint(cell, CostModel())
    assert fingerprint(cell, CostModel()) == base
    assert fingerprint(cell, CostModel(speed=0.4)) != base
    data = yaml.safe_load(SHIPPED.read_text())
    data["cube"]["size"] = 0.056
    assert fingerprint(cell_from_dict(data), CostModel()) != base
    data = yaml.safe_load(SHIPPED.read_text())
    data["camera"]["xyz"] = [0, 0, 3]            # the camera does not change the graph
    assert fingerprint(cell_from_dict(data), CostModel()) == base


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
