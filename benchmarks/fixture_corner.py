"""How much tool line beside a convex corner no head placement can support (the clearance rule, eq. 21–22).

    python benchmarks/fixture_corner.py [--alpha 90] [--step 1] [--turn 1]

Why: under the seed's rule a head keeps d_min…d_max from the whole tool
line, so near a convex corner of angle α < 120° the head that supports the
corner leaves a wedge of α − 60° beside one of its sides, too narrow for the
60° corner of the next head. This measures the smallest gap that leaves, by
brute force on a grid, with its own geometry (nothing from the planner): the
corner at the origin, edge 1 along +x, edge 2 at angle α, the part between
them. Every head pose on the grid (centroid every `step` mm, heading every
`turn` degrees over the 120° that an equilateral triangle repeats) with its
polygon distance to the two edges within [d_min, d_max] is a candidate. For
every candidate C supporting the corner point, its support run along each
edge from the corner, and the earliest support start along that edge of a
candidate overlapping neither C nor the head chosen for the other edge; the
gap is the difference, and the C whose larger gap is least wins. A gap > 0 for
every C means no placement supports the whole corner (to the grid's
resolution: more heads do not help, since whichever head supports the first
point after C's run is one of the candidates). Samples along the edges are
every 0.5 mm; a point counts as supported within d_max. The three heads
found are then held to the project's validator (`check_plan`, exact
support windows) on the two edges near the corner.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

L, D_MIN, D_MAX = 100.0, 5.0, 20.0  # the shipped defaults (docs/fixture.md, "Parameters")
EDGE = 200.0  # mm of each edge considered (a neighbour's support starts well within it)
DS = 0.5  # mm between samples along an edge


def triangles(poses: np.ndarray) -> np.ndarray:
    """(k, 3) poses (x, y, θ: centroid → vertex 0) → (k, 3, 2) vertices, counter-clockwise."""
    ang = poses[:, 2:3] + np.array([0.0, 2.0, 4.0]) * math.pi / 3.0
    r = L / math.sqrt(3.0)
    return np.stack([poses[:, :1] + r * np.cos(ang), poses[:, 1:2] + r * np.sin(ang)], axis=-1)


def point_triangle(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """(P, 2) points, (k, 3, 2) triangles → (k, P) distances (0 inside)."""
    a, b = tri[:, :, None, :], np.roll(tri, -1, axis=1)[:, :, None, :]
    ab, ap = b - a, p[None, None] - a
    t = np.clip((ap * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
    dist = np.linalg.norm(ap - t[..., None] * ab, axis=-1).min(axis=1)
    cross = ab[..., 0] * ap[..., 1] - ab[..., 1] * ap[..., 0]
    return np.where(np.all(cross > 0.0, axis=1), 0.0, dist)


def edge_distance(tri: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Distance from each triangle to the edge from the origin along unit u (EDGE + 2 L long), for triangles
    inside the corner (they do not cross the edge): a vertex and the edge, or an end of the edge and a side."""
    length = EDGE + 2.0 * L  # the tool line goes on past the stretch where support is sampled
    t = np.clip(tri @ u, 0.0, length)
    to_vertex = np.linalg.norm(tri - t[..., None] * u, axis=-1).min(axis=1)
    ends = np.stack([np.zeros(2), length * u])
    return np.minimum(to_vertex, point_triangle(ends, tri).min(axis=1))


def candidates(alpha: float, step: float, turn: float, box: list | None = None) -> np.ndarray:
    """Grid poses inside the corner whose distance to the two edges is within [d_min, d_max];
    box (x, y, θ°, r): only centroids within r mm of (x, y) and headings within r degrees of θ."""
    u2 = np.array([math.cos(math.radians(alpha)), math.sin(math.radians(alpha))])
    xs = np.arange(-EDGE, EDGE, step)
    X, Y = np.meshgrid(xs, xs)
    headings = np.arange(0.0, 120.0, turn)
    if box is not None:
        X, Y = np.meshgrid(
            np.arange(box[0] - box[3], box[0] + box[3] + 1e-9, step),
            np.arange(box[1] - box[3], box[1] + box[3] + 1e-9, step),
        )
        headings = np.arange(box[2] - box[3], box[2] + box[3] + 1e-9, turn)
    c = np.column_stack([X.ravel(), Y.ravel()])
    inside = (c[:, 1] > 0) & (c[:, 0] * u2[1] - c[:, 1] * u2[0] > 0)
    near = np.minimum(np.abs(c[:, 1]), np.abs(c @ np.array([u2[1], -u2[0]]))) <= L / math.sqrt(3) + D_MAX
    c = c[inside & near & (np.hypot(c[:, 0], c[:, 1]) < EDGE)]
    out = []
    for th in np.radians(headings):
        poses = np.column_stack([c, np.full(len(c), th)])
        tri = triangles(poses)
        within = np.all((tri[..., 1] > 0) & (tri[..., 0] * u2[1] - tri[..., 1] * u2[0] > 0), axis=1)  # on the part
        d = np.minimum(edge_distance(tri, np.array([1.0, 0.0])), edge_distance(tri, u2))
        out.append(poses[within & (d >= D_MIN) & (d <= D_MAX)])
    return np.vstack(out)


def runs(poses: np.ndarray, u: np.ndarray) -> np.ndarray:
    """(k, n) support flags of each pose at samples 0, DS, 2 DS, … along edge u."""
    s = np.arange(0.0, EDGE, DS)
    out = np.zeros((len(poses), len(s)), bool)
    for a in range(0, len(poses), 4000):
        out[a : a + 4000] = point_triangle(s[:, None] * u, triangles(poses[a : a + 4000])) <= D_MAX
    return out


def overlap(t1: np.ndarray, many: np.ndarray) -> np.ndarray:
    """Interiors of t1 (3, 2) and each of many (k, 3, 2) intersect (separating axes; touching is allowed)."""

    def normals(tri: np.ndarray) -> np.ndarray:
        e = np.roll(tri, -1, axis=-2) - tri
        return np.stack([e[..., 1], -e[..., 0]], axis=-1)

    def apart(p: np.ndarray, q: np.ndarray) -> np.ndarray:  # (k, 3 points, 3 axes) projections
        return np.any((p.max(1) <= q.min(1) + 1e-6) | (q.max(1) <= p.min(1) + 1e-6), axis=1)

    a1, a2 = normals(t1), normals(many)
    sep = apart(np.broadcast_to(t1 @ a1.T, (len(many), 3, 3)), many @ a1.T)
    sep |= apart(np.einsum("pj,kaj->kpa", t1, a2), np.einsum("kpj,kaj->kpa", many, a2))
    return ~sep


def corner_gap(alpha: float, step: float, turn: float, around: list | None = None) -> tuple[float, list | None]:
    """The least, over heads C supporting the corner, of the larger gap C leaves on its two edges, and
    the heads that give it: C, the next head along edge 1, the next along edge 2.

    around (x, y, θ°, r): corner heads only within r mm and r degrees of that pose, on a grid twice as
    fine (a refinement of an earlier result)."""
    u1 = np.array([1.0, 0.0])
    u2 = np.array([math.cos(math.radians(alpha)), math.sin(math.radians(alpha))])
    poses = candidates(alpha, step, turn)
    r_corner = L / math.sqrt(3.0) + D_MAX
    corner = poses if around is None else candidates(alpha, 0.5 * step, 0.5 * turn, around)
    corner = corner[np.hypot(corner[:, 0], corner[:, 1]) < r_corner + 1.0]
    corner = corner[runs(corner, u1)[:, 0]]
    best, arg = math.inf, None
    sides = []
    for u in (u1, u2):  # neighbours: heads near the edge, their support along it
        along, off = poses[:, :2] @ u, np.abs(poses[:, 0] * u[1] - poses[:, 1] * u[0])
        near = poses[(along > 0.0) & (off < r_corner)]
        r = runs(near, u)
        keep = r.any(1)
        start = r[keep].argmax(1)
        order = np.argsort(start)
        sides.append((u, near[keep][order], start[order]))
    runs_c = [runs(corner, u) for u in (u1, u2)]
    tris_c = triangles(corner)
    best, arg = math.inf, None
    for i in range(len(corner)):
        worst, picked = -math.inf, [corner[i]]
        for (u, near, start), rc in zip(sides, runs_c):
            f = int(np.argmin(rc[i])) if not rc[i].all() else rc.shape[1]  # first sample C leaves
            gap, pose = _first_free([tris_c[i]] + [triangles(h[None])[0] for h in picked[1:]], near, start, f)
            worst, picked = max(worst, gap * DS), picked + [pose]
            if worst >= best or pose is None:
                break
        if worst < best:
            best, arg = worst, picked
    return best, arg


def _first_free(placed: list, near: np.ndarray, start: np.ndarray, f: int) -> tuple[float, np.ndarray | None]:
    """Samples from f to the earliest support start of a head overlapping none of `placed`, and that head
    (negative: the two supports overlap)."""
    tris = triangles(near)
    for a in range(0, len(tris), 20000):
        clash = np.zeros(len(tris[a : a + 20000]), bool)
        for tri in placed:
            clash |= overlap(tri, tris[a : a + 20000])
        free = np.flatnonzero(~clash)
        if len(free):
            return float(start[a + free[0]] - f), near[a + free[0]]
    return math.inf, None


def check(alpha: float, heads: list) -> list:
    """The project's validator on the corner and the three heads: an open path along the two edges
    (EDGE + 2 L each), the part on its left; only violations within EDGE/2 of the corner matter here."""
    from manipla.fixture.parameters import FixtureParameters
    from manipla.fixture.validate import check_plan

    u2 = np.array([math.cos(math.radians(alpha)), math.sin(math.radians(alpha))])
    arm = EDGE + 2.0 * L
    p = FixtureParameters()
    plan = {
        "path": {"kind": "open", "part_side": "left", "points": [list(arm * u2), [0.0, 0.0], [arm, 0.0]]},
        "parameters": {"head": {"side": L}, "d_min": D_MIN, "d_max": D_MAX, "D_max": p.D_max, "max_unsupported": 0.0},
        "heads": [{"x": float(h[0]), "y": float(h[1]), "theta": float(h[2]), "fragment": 0} for h in heads],
        "breaks": [],
    }
    out = []
    for v in check_plan(plan):
        if v.kind == "support":
            start = float(v.message.split("arc length ")[1])
            if start + v.value < arm - 0.5 * EDGE or start > arm + 0.5 * EDGE:
                continue  # beyond the three heads: the rest of the line is not this corner's
        out.append(v)
    return out


def main() -> None:
    global EDGE
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--alpha", type=float, nargs="+", default=[90.0], help="corner angles (degrees)")
    ap.add_argument("--step", type=float, default=1.0, help="grid of head centroids (mm)")
    ap.add_argument("--turn", type=float, default=1.0, help="grid of head headings (degrees)")
    ap.add_argument("--edge", type=float, default=EDGE, help="mm of each edge where neighbours are sought")
    ap.add_argument(
        "--around",
        type=float,
        nargs=4,
        metavar=("X", "Y", "DEG", "R"),
        help="refine: corner heads within R mm and R degrees of this pose only, grid twice as fine",
    )
    args = ap.parse_args()
    EDGE = args.edge
    print(f"L = {L:g} mm, d_min = {D_MIN:g} mm, d_max = {D_MAX:g} mm; grid {args.step:g} mm, {args.turn:g}°")
    for alpha in args.alpha:
        gap, heads = corner_gap(alpha, args.step, args.turn, args.around)
        print(
            f"alpha {alpha:5.1f}°: least unsupported stretch beside the corner {max(gap, 0.0):5.2f} mm"
            + (f" (the supports overlap by {-gap:.2f} mm on the tighter edge)" if gap < 0 else "")
        )
        if heads is None or any(h is None for h in heads):
            continue
        names = ("corner head", "next head along edge 1", "next head along edge 2")
        for name, h in zip(names, heads):
            print(f"  {name}: x {h[0]:.1f}, y {h[1]:.1f}, θ {math.degrees(h[2]):.1f}°")
        found = check(alpha, [heads[2], heads[0], heads[1]])
        print(
            "  the validator (manipla fixture check's rules) near the corner: "
            + ("no violation" if not found else "; ".join(v.message for v in found))
        )


if __name__ == "__main__":
    main()
