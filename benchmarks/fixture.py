"""The fixture planner measured on every shipped example, and its head count against CP-SAT's minimum.

    python benchmarks/fixture.py [--cpsat-time 60] [--no-cpsat]

Per example: unsupported cutting time by the validator and by the tests'
independent re-check (tests/fixture/recheck.py), the time of each stage (Head-CSP alone, Base-CSP + PKM-CSP,
timing, the whole hierarchy, the validator), nodes and backtracks per CSP
level, heads, base moves, the length of the machining-support timeline and
the tool's total wait in it, and
the NLP head placement started from the Head-CSP's heads (variables,
constraints, solve time, largest head–tool-line distance).

Reference: the stabiliser's head placement as a CP-SAT model on the same
discretised domain as the Head-CSP (`SegmentPlacer.head_at`: anchors every
5 mm along each segment at the middle, near and far distances, each turned in
1° steps until it fits; the seed's corner heads; the Head-CSP's own heads),
minimising the number of heads: a loop through the chosen heads in tool
order (one predecessor and one successor each, exactly one step across arc
length 0, so it goes once round), a step only between heads that do not
overlap, are within D_max (eq. 23–26) and leave at most search_gap of
tool line between their support windows, and no two chosen heads overlap.
CP-SAT runs on one worker (the machine is shared).
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import platform
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from manipla.fixture import coverage
from manipla.fixture.geometry import head_vertices, point_segment_distances
from manipla.fixture.head_csp import plan_heads
from manipla.fixture.motion import MotionPlanner
from manipla.fixture.timing import time_plan
from manipla.fixture.nlp import place_heads_nlp
from manipla.fixture.placement import Placer
from manipla.fixture.contour import VertexType
from manipla.fixture.planfile import fixture_to_dict, plan_to_dict
from manipla.fixture.segments import SegmentPlacer
from manipla.fixture.system import plan_fixture
from manipla.fixture.validate import check_plan
from manipla.fixture.workpiece import load_workpiece

EXAMPLES = ("stabiliser", "drilling", "acute")
# the independent re-check of the tests (its own geometry, nothing from manipla): unsupported cutting time
_spec = importlib.util.spec_from_file_location("recheck", Path(__file__).parents[1] / "tests/fixture/recheck.py")
RECHECK = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(RECHECK)
GRID = 5.0  # mm between anchors: the Head-CSP's coarse scan step


def timed(fn, *args, **kw):
    t = time.perf_counter()
    out = fn(*args, **kw)
    return out, time.perf_counter() - t


# -- one example through the planner ---------------------------------------------------------
def measure(name: str) -> dict:
    w = load_workpiece(f"examples/fixture/{name}.yaml")
    hp, t_heads = timed(plan_heads, w.path, w.params)
    mp = MotionPlanner(hp.heads, w.params)
    base, t_motion = timed(mp.solve)
    pkm = base.lower
    t_timing = 0.0
    if base.solved and pkm is not None and pkm.solved:
        _, t_timing = timed(
            time_plan, hp.analysis, hp.heads, hp.segment, hp.breaks, w.operation, base.values, pkm.values, w.params
        )
    fp, t_all = timed(plan_fixture, w)
    data = fixture_to_dict(fp, name)
    data["operation"] = vars(w.operation).copy()
    violations, t_check = timed(check_plan, data)
    nlp = place_heads_nlp(w.path, w.params, csp_plan=fp.heads)
    steps = [s for a in data["motion"]["agents"] for s in a["steps"]]
    return {
        "name": name,
        "status": fp.status,
        "heads": len(fp.heads.heads),
        "t_heads": t_heads,
        "t_motion": t_motion,
        "t_timing": t_timing,
        "t_all": t_all,
        "t_check": t_check,
        "levels": [_level(fp.heads.stats), _level(fp.base.stats), _level(fp.pkm.stats if fp.pkm else None)],
        "moves": sum(bool(s["b"]["pivots"]) for s in steps),
        "violations": len(violations),
        "unsupported": sum(v.value for v in violations if v.kind == "unsupported"),
        "recheck": RECHECK.unsupported_time(data),
        "timeline": data["motion"].get("tool", {}).get("end", float("nan")),
        "wait": sum(x["duration"] for x in data["motion"].get("tool", {}).get("waits", [])),
        "nlp": nlp,
        "plan": fp.heads,
    }


def _level(stats) -> str:
    return "–" if stats is None else f"{stats.nodes}/{stats.backtracks}"


# -- the CP-SAT reference --------------------------------------------------------------------
def candidate_heads(plan) -> tuple[np.ndarray, np.ndarray]:
    """Poses (K, 3) of the Head-CSP's discretised domain and their arc lengths (K,) along the tool line."""
    an, p = plan.analysis, plan.params
    sp = SegmentPlacer(Placer(an, p))
    mid = 0.5 * (p.d_min + p.d_max)
    poses, arcs = [], []
    for j, seg in enumerate(an.segments):
        for u in np.arange(0.5 * p.head.side, seg.length - 0.25 * p.head.side + 1e-9, GRID):
            for d in (mid, p.d_min + 0.5, p.d_max - 0.5):
                pose = sp.head_at(j, float(u), d)
                if pose is not None:
                    poses.append(pose)
                    arcs.append(seg.s0 + u)
        for option in sp.corner_options(seg.end):
            poses += list(option)
            arcs += [float(an.cum[seg.end])] * len(option)
    poses += list(plan.heads)
    arcs += list(_arc_of(an, plan.heads))
    return np.array(poses), np.array(arcs) % an.cum[-1]


def _arc_of(an, heads: np.ndarray) -> np.ndarray:
    a, b = an.points[: an.n_edges], an.points[(np.arange(an.n_edges) + 1) % len(an.points)]
    e = np.argmin(point_segment_distances(heads[:, :2], a, b), axis=1)
    t = np.einsum("kd,kd->k", heads[:, :2] - a[e], an.tangents[e])
    return an.cum[e] + np.clip(t, 0.0, np.linalg.norm(b[e] - a[e], axis=1))


def support_windows(plan, poses: np.ndarray, arcs: np.ndarray) -> np.ndarray:
    """(K, 2) first and last arc length (unwrapped around each head's arc) of tool line within d_max."""
    an, p = plan.analysis, plan.params
    reach = p.head.side + 2.0 * p.d_max
    out = np.full((len(poses), 2), np.nan)
    for k, (pose, s) in enumerate(zip(poses, arcs)):
        rel = np.arange(-reach, reach + 1e-9, coverage.STEP)
        ok = coverage.supported(coverage.sample(an, s - reach, s + reach)[: len(rel)], pose[None], p.head.side, p.d_max)
        if ok.any():
            out[k] = s + rel[np.flatnonzero(ok)[[0, -1]]]
    return out


def _near_corner(an, arcs: np.ndarray, reach: float) -> np.ndarray:
    """Candidates within `reach` of arc length of a vertex that is not a straight continuation."""
    total = float(an.cum[-1])
    corners = np.array([an.cum[v] for v, t in enumerate(an.types) if t is not VertexType.STRAIGHT])
    d = np.abs((arcs[:, None] - corners[None] + total / 2) % total - total / 2)
    return (d <= reach).any(axis=1)


def _loop(solver, x, y, src, dst) -> list[int]:
    """The chosen heads in loop order, from the arc crossing arc length 0's successor on."""
    nxt = {int(a): int(b) for k, (a, b) in enumerate(zip(src, dst)) if solver.Value(y[k])}
    if not nxt:
        return []
    k = next(iter(nxt))
    order = [k]
    while nxt[order[-1]] != k and len(order) <= len(nxt):
        order.append(nxt[order[-1]])
    return order


def close_pairs(c: np.ndarray, radius: float, chunk: int = 512) -> tuple[np.ndarray, np.ndarray]:
    """Ordered index pairs (i ≠ j) of points within radius (row blocks keep the memory small)."""
    out_i, out_j = [], []
    for start in range(0, len(c), chunk):
        d = np.linalg.norm(c[start : start + chunk, None] - c[None], axis=-1)
        i, j = np.nonzero(d <= radius)
        keep = i + start != j
        out_i.append(i[keep] + start)
        out_j.append(j[keep])
    return np.concatenate(out_i), np.concatenate(out_j)


def pair_geometry(ta: np.ndarray, tb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Overlap flags and gaps of triangle pairs (P, 3, 2) × (P, 3, 2) (separating axes, vertex–side distances)."""
    overlap = np.ones(len(ta), bool)
    for tri in (ta, tb):
        e = np.roll(tri, -1, axis=1) - tri
        axes = np.stack([e[..., 1], -e[..., 0]], -1) / np.linalg.norm(e, axis=-1, keepdims=True)
        pa, pb = np.einsum("pvd,pad->pva", ta, axes), np.einsum("pvd,pad->pva", tb, axes)
        apart = (pa.max(1) <= pb.min(1) + 1e-6) | (pb.max(1) <= pa.min(1) + 1e-6)
        overlap &= ~apart.any(-1)
    gap = np.full(len(ta), np.inf)
    for s, t in ((ta, tb), (tb, ta)):
        a, b = t, np.roll(t, -1, axis=1)
        for v in range(3):
            pt = s[:, v : v + 1]
            ab, ap = b - a, pt - a
            u = np.clip((ap * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
            gap = np.minimum(gap, np.linalg.norm(ap - u[..., None] * ab, axis=-1).min(-1))
    return overlap, np.where(overlap, 0.0, gap)


def cpsat_fewest_heads(plan, time_limit: float) -> dict:
    """Fewest heads on the Head-CSP's domain, by CP-SAT (closed contour: one circuit through the heads)."""
    from ortools.sat.python import cp_model  # only here: --no-cpsat runs without OR-Tools

    t0 = time.perf_counter()
    an, p = plan.analysis, plan.params
    poses, arcs = candidate_heads(plan)
    win = support_windows(plan, poses, arcs)
    keep = ~np.isnan(win[:, 0])
    poses, arcs, win = poses[keep], arcs[keep], win[keep]
    total = float(an.cum[-1])
    tris = head_vertices(poses, p.head.side)
    i, j = close_pairs(poses[:, :2], 2 * p.head.circumradius + p.D_max)
    ahead = (arcs[j] - arcs[i]) % total
    overlap, gap = pair_geometry(tris[i], tris[j])
    shift = arcs[i] + ahead - arcs[j]  # unwraps j's window next to i's
    follows = (ahead > 0) & (ahead < total / 2) & (win[j, 1] + shift > win[i, 1])
    linked = follows & ~overlap & (gap <= p.D_max) & (win[j, 0] + shift - win[i, 1] <= p.search_gap)
    model = cp_model.CpModel()
    x = [model.NewBoolVar(f"h{k}") for k in range(len(poses))]
    src, dst = i[linked], j[linked]
    y = [model.NewBoolVar(f"a{k}") for k in range(len(src))]
    into, out = [[] for _ in x], [[] for _ in x]
    for k, (a, b) in enumerate(zip(src, dst)):
        out[a].append(y[k])
        into[b].append(y[k])
    for k in range(len(x)):  # a chosen head has one predecessor and one successor in tool order
        model.Add(sum(into[k]) == x[k])
        model.Add(sum(out[k]) == x[k])
    # exactly one arc passes arc length 0, so the chosen heads form one loop round the contour once
    model.Add(sum(y[k] for k in np.flatnonzero(arcs[src] + ahead[linked] >= total)) == 1)
    # along a straight stretch the order of the loop keeps non-neighbours apart; near corners it may not
    corner = _near_corner(an, arcs, 2.0 * p.head.side)
    clash = overlap & (i < j) & (corner[i] | corner[j])
    for a, b in zip(i[clash], j[clash]):
        model.AddBoolOr([x[a].Not(), x[b].Not()])
    model.Minimize(sum(x))
    built = time.perf_counter() - t0
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.max_time_in_seconds = time_limit
    status = solver.Solve(model)
    chosen = _loop(solver, x, y, src, dst)
    data = plan_to_dict(
        replace(plan, heads=poses[chosen], fragment=np.zeros(len(chosen), int), segment=np.zeros(len(chosen), int))
    )
    return {
        "status": solver.StatusName(status),
        "clauses": int(clash.sum()),
        "violations": len(check_plan(data)) if chosen else None,
        "heads": int(solver.ObjectiveValue()),
        "bound": int(math.ceil(solver.BestObjectiveBound() - 1e-6)),
        "candidates": len(poses),
        "arcs": len(y),
        "build_s": built,
        "solve_s": solver.WallTime(),
        "time_s": time.perf_counter() - t0,
    }


# -- report ------------------------------------------------------------------------------------
def table(rows: list[dict]) -> str:
    head = (
        "| example | plan | heads | base moves | timeline s | wait s | unsupported s (check / re-check) | Head-CSP s | Base+PKM s | timing s | all s "
        "| check s | nodes/backtracks head · base · pkm | NLP vars / nonlin / lin | NLP iters | NLP build + solve s "
        "| NLP max d mm |"
    )
    out = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        n = r["nlp"]
        out.append(
            f"| {r['name']} | {r['status']} ({r['violations']} violations) | {r['heads']} | {r['moves']} "
            f"| {r['timeline']:.1f} | {r['wait']:.1f} | {r['unsupported']:.2f} / {r['recheck']:.2f} "
            f"| {r['t_heads']:.2f} | {r['t_motion']:.2f} | {r['t_timing']:.3f} "
            f"| {r['t_all']:.2f} | {r['t_check']:.2f} | {' · '.join(r['levels'])} "
            f"| {n.variables} / {n.nonlinear} / {n.linear} | {n.iterations} "
            f"| {n.build_s:.2f} + {n.solve_s:.2f} | {n.max_distance:.2f}"
            f"{'' if n.success else ' (' + n.status + ')'} |"
        )
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cpsat-time", type=float, default=60.0, help="CP-SAT time limit, s (default 60)")
    ap.add_argument("--no-cpsat", action="store_true", help="skip the CP-SAT reference (while iterating)")
    args = ap.parse_args()
    print(
        f"machine: {platform.machine()}, {platform.processor() or platform.system()}, "
        f"{__import__('os').cpu_count()} cores (shared); Python {platform.python_version()}\n"
    )
    rows = [measure(name) for name in EXAMPLES]
    print(table(rows))
    stab = rows[0]
    if args.no_cpsat:
        return
    ref = cpsat_fewest_heads(stab["plan"], args.cpsat_time)
    print(
        f"\nCP-SAT, stabiliser, fewest heads on the Head-CSP's domain: {ref['status']}, {ref['heads']} heads "
        f"(bound {ref['bound']}; the validator finds {ref['violations']} violations in its heads); "
        f"{ref['candidates']} candidate heads, {ref['arcs']} arcs, {ref['clauses']} overlap clauses; "
        f"build {ref['build_s']:.2f} s, solve {ref['solve_s']:.2f} s (1 worker)\n"
    )
    print("| stabiliser | heads | time s |\n|---|---|---|")
    print(f"| manipla (Head-CSP) | {stab['heads']} | {stab['t_heads']:.2f} |")
    print(f"| CP-SAT ({ref['status'].lower()}) | {ref['heads']} | {ref['time_s']:.2f} |")
    print(f"| ratio manipla / CP-SAT | {stab['heads'] / ref['heads']:.3f} | {stab['t_heads'] / ref['time_s']:.3f} |")


if __name__ == "__main__":
    main()
