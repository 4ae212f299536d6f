"""The cell's posture table and grasp graph, cached on disk.

Building them takes tens of seconds (every posture's IK, every regrasp
transit checked densely); they depend only on the cell (its file and its
robot models) and the cost model, so they are saved under the user cache
(``$MANIPLA_CACHE/rubik``) keyed by a fingerprint of both, written
atomically (temporary file, then rename) with a SHA-256 checksum and a
format version; a damaged or stale file is rebuilt.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from pathlib import Path

import numpy as np

from manipla.core import cache_folder

from .cell import Cell
from .costs import CostModel
from .graph import Edge, GraspGraph
from .postures import Posture, PostureTable, build_posture_table

VERSION = 2


# The modules whose code decides what the cached tables contain.
_CODE = (
    "cell.py",
    "collision.py",
    "costs.py",
    "graph.py",
    "grasps.py",
    "ik.py",
    "motion.py",
    "postures.py",
    "orientation.py",
)


def fingerprint(cell: Cell, costs: CostModel) -> str:
    """Everything the posture table and the graph depend on: the cell's
    arms, cube size and handling point, table, gripper and clearance, the
    robot files and models (every frame and joint), the cost model, and the
    code that builds them."""
    h = hashlib.sha256()
    relevant = {
        "arms": cell.source.get("arms"),
        "size": cell.cube_size,
        "handling": cell.handling_point.tolist(),
        "table": [cell.table_centre.tolist(), cell.table_half.tolist()],
        "gripper": dataclasses.asdict(cell.gripper),
        "clearance": cell.clearance,
    }
    h.update(
        json.dumps(
            {"version": VERSION, "cell": relevant, "costs": dataclasses.asdict(costs)}, sort_keys=True, default=str
        ).encode()
    )
    for arm in cell.arms:
        robot, m = arm.robot, arm.robot.model
        h.update(str(robot.source_digest).encode())
        h.update(f"{robot.tool_frame}{[j.shortname() for j in m.joints]}".encode())
        for frame in m.frames:
            h.update(f"{frame.name}{frame.parentJoint}".encode() + np.round(frame.placement.homogeneous, 12).tobytes())
        for placement in m.jointPlacements:
            h.update(np.round(placement.homogeneous, 12).tobytes())
        for values in (
            m.lowerPositionLimit,
            m.upperPositionLimit,
            robot.limits.velocity,
            robot.limits.acceleration,
            arm.base,
            arm.home,
        ):
            h.update(np.asarray(values, float).round(12).tobytes())
        for c in robot.capsules:
            h.update(f"{c.body}{np.round(c.a, 12)}{np.round(c.b, 12)}{c.radius}".encode())
    here = Path(__file__).parent
    for name in _CODE:
        h.update((here / name).read_bytes())
    return h.hexdigest()[:24]


def load_graph(
    cell: Cell, costs: CostModel, cache: str | os.PathLike | None = None, progress: bool = False
) -> tuple[GraspGraph, bool]:
    """The cell's graph, from the cache when a valid copy is there; (graph, was_cached)."""
    folder = cache_folder(cache) / "rubik"
    path = folder / f"{fingerprint(cell, costs)}.npz"
    graph = _read(path, cell, costs)
    if graph is not None:
        return graph, True
    table = build_posture_table(cell)
    graph = GraspGraph(table, costs, progress=progress)
    _write(path, graph)
    return graph, False


def _write(path: Path, graph: GraspGraph) -> None:
    P = graph.table.postures
    E = graph.edges
    arrays = {
        "version": np.array(VERSION),
        "posture_ints": np.array([[p.arm, p.approach, p.jaw, p.depth, p.branch] for p in P], dtype=np.int64),
        "posture_q": np.array([p.q for p in P]),
        "posture_pre": np.array([p.pregrasp for p in P]),
        "pair_ok": graph.table.pair_ok,
        "roll_sign": np.array(graph.table.roll_sign),
        "edge_ints": np.array([[e.source, e.target, e.mover, e.reorient, e.straight] for e in E], dtype=np.int64),
        "edge_cost": np.array([e.cost for e in E]),
        "dist_to": graph.dist_to,
        "succ": graph.succ,
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(f".{os.getpid()}.partial")
    with open(partial, "wb") as f:
        np.savez(f, **arrays)
    digest = hashlib.sha256(partial.read_bytes()).hexdigest()
    partial.with_suffix(".sha").write_text(digest)
    os.replace(partial.with_suffix(".sha"), path.with_suffix(".sha256"))
    os.replace(partial, path)


def _posture_ints(ints: np.ndarray) -> tuple[int, int, int, int, int]:
    """(arm, approach, jaw, depth, branch) of a cached posture."""
    arm, approach, jaw, depth, branch = (int(v) for v in ints)
    return arm, approach, jaw, depth, branch


def _read(path: Path, cell: Cell, costs: CostModel) -> GraspGraph | None:
    checksum = path.with_suffix(".sha256")
    if not (path.is_file() and checksum.is_file()):
        return None
    data = path.read_bytes()
    if hashlib.sha256(data).hexdigest() != checksum.read_text().strip():
        return None
    try:
        with np.load(path) as z:
            if int(z["version"]) != VERSION:
                return None
            postures = [
                Posture(*_posture_ints(ints), q, pre)
                for ints, q, pre in zip(z["posture_ints"], z["posture_q"], z["posture_pre"])
            ]
            table = PostureTable(cell, postures)
            for i, p in enumerate(postures):
                table.by_key.setdefault((p.arm, p.approach, p.jaw, p.depth), []).append(i)
            table.pair_ok = z["pair_ok"]
            first, second = (float(x) for x in z["roll_sign"])
            table.roll_sign = (first, second)
            edges = [
                Edge(s, t, m, bool(r), c, bool(st))
                for (s, t, m, r, st), c in zip(z["edge_ints"].tolist(), z["edge_cost"].tolist())
            ]
            cached = (z["dist_to"], z["succ"])
    except (OSError, KeyError, ValueError):
        return None
    return GraspGraph(table, costs, edges=edges, cached_costs=cached)
