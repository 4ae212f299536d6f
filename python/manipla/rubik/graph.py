"""The grasp-state graph: how the two-handed hold can change between turns.

A node is a cube orientation R (24) with both arms holding it in two
coexisting postures. An edge is one regrasp: arm X releases and retreats;
the other arm, still holding the cube (sideways only with at least the
cell's solo_hold_layers), may reorient it (a quarter or half
turn about a world axis, X waiting at home meanwhile); X approaches and
grasps again. Its cost is the execution time of that motion (costs.py).
Each transit is checked for collisions along the straight joint-space line
(by the motion planner's own dense test),
then through the arm's home; an edge for which neither is free keeps a
flag and an estimated detour time, and its path is planned with OMPL when
the plan is realised.

The cheapest regrasp sequences from every hold to every turn-ready hold
(Dijkstra, scipy) make the per-solution search a small dynamic programme
(sequencer.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from .motion import MotionPlanner, Scene
from .costs import CostModel
from .orientation import FACES, NORMALS, OPPOSITE, ROTATIONS, quarter_rotation, rotation_index
from .postures import AXES, Posture, PostureTable

DETOUR_S = 2.0  # estimated extra time of a transit that must be planned around an obstacle
REORIENTATIONS = [np.eye(3, dtype=int)] + [quarter_rotation(AXES[a], k) for a in (0, 2, 4) for k in (1, 2, 3)]


@dataclass(frozen=True)
class Edge:
    source: int
    target: int
    mover: int  # the arm that lets go and grasps again
    reorient: bool  # the holding arm turns the cube meanwhile
    cost: float
    straight: bool  # its transits are collision-free along the fixed routes (straight, or through home)


class GraspGraph:
    """Nodes (r, posture of arm 0, posture of arm 1), regrasp edges, all-pairs costs."""

    def __init__(
        self,
        table: PostureTable,
        costs: CostModel,
        edges: list[Edge] | None = None,
        progress: bool = False,
        cached_costs=None,
    ):
        self.table = table
        self.costs = costs
        cell = table.cell
        pairs = [
            (i, k)
            for i in range(len(table.postures))
            for k in range(len(table.postures))
            if table.pair_ok[i, k] and table.postures[i].arm == 0
        ]
        self.nodes = [(r, a, b) for r in range(len(ROTATIONS)) for a, b in pairs]
        self.index = {n: i for i, n in enumerate(self.nodes)}
        self._transit_cache: dict = {}
        self._grasps: dict = {}
        self._posture_grasps: dict = {}
        self._rolls: dict = {}  # (posture, quarters) → the posture a wrist roll leads to
        self._turns: dict = {}  # (orientation, face, quarters) → the orientation after
        self.motions = MotionPlanner(cell)
        self._times = self._time_matrix()
        self.edges = self._build_edges(progress) if edges is None else edges
        self.dist_to, self.succ = self._to_targets(cached_costs)

    # -- nodes -------------------------------------------------------------
    def grasps(self, node: int):
        """The two arms' grasps (cube frame) in a node."""
        if node not in self._grasps:
            r, a, b = self.nodes[node]
            self._grasps[node] = (self._grasp_of(a, r), self._grasp_of(b, r))
        return self._grasps[node]

    def _grasp_of(self, pid: int, r: int):
        key = (pid, r)
        if key not in self._posture_grasps:
            self._posture_grasps[key] = self.table.postures[pid].grasp(ROTATIONS[r])
        return self._posture_grasps[key]

    def ready_for(self, node: int, face: str) -> int | None:
        """The arm holding `face` one layer deep if the other holds the
        opposite face two layers deep (the only hold that turns `face`)."""
        ga, gb = self.grasps(node)
        for arm, (g, h) in enumerate(((ga, gb), (gb, ga))):
            if g.face == face and g.depth == 1 and h.face == OPPOSITE[face] and h.depth == 2:
                return arm
        return None

    def turn(self, node: int, face: str, quarters: int, turner: int):
        """Node after turning `face` by quarters·90° (about its outward normal,
        relative to the rest) with arm `turner`'s wrist roll, and the roll
        motion (Δq6); None when the wrist roll's limits forbid it."""
        r, a, b = self.nodes[node]
        dq6 = -quarters * np.pi / 2 * self.table.roll_sign[turner]
        target = self._rolled((a, b)[turner], quarters, dq6)
        if target is None:
            return None
        r_new = r if turner == self.ready_for(node, face) else self._turned(r, face, quarters)
        new = (r_new, target if turner == 0 else a, target if turner == 1 else b)
        return (self.index[new], dq6) if new in self.index else None

    def _rolled(self, pid: int, quarters: int, dq6: float) -> int | None:
        """The posture the wrist roll dq6 takes posture `pid` to (its jaws turned by quarters), if
        any: it depends on the posture alone, so it is worked out once (turn asks it per node)."""
        key = (pid, quarters)
        if key not in self._rolls:
            postures = self.table.postures
            p = postures[pid]
            jaw = np.rint(quarter_rotation(AXES[p.approach], -quarters) @ AXES[p.jaw]).astype(int)
            target = None
            for other in self.table.by_key.get((p.arm, p.approach, _axis(jaw), p.depth), []):
                q = postures[other]
                if q.branch == p.branch and abs(q.q[-1] - p.q[-1] - dq6) < 1e-6:
                    target = other
            self._rolls[key] = target
        return self._rolls[key]

    def _turned(self, r: int, face: str, quarters: int) -> int:
        """The cube orientation after the layers other than `face` turn with it (the whole cube
        rotates about the face's normal), once per orientation, face and quarters."""
        key = (r, face, quarters)
        if key not in self._turns:
            R = ROTATIONS[r]
            self._turns[key] = rotation_index(quarter_rotation(R @ NORMALS[face], -quarters) @ R)
        return self._turns[key]

    # -- edges -------------------------------------------------------------
    def _build_edges(self, progress: bool) -> list[Edge]:
        from tqdm import tqdm

        cell = self.table.cell
        edges = []
        for u, (r, a, b) in enumerate(
            tqdm(self.nodes, desc="grasp graph", unit="state", disable=not progress, leave=False)
        ):
            R = ROTATIONS[r]
            for mover in (0, 1):
                holder_pid = (b, a)[mover]
                if not may_hold_alone(self.table.postures[holder_pid], cell.gripper.solo_hold_layers):
                    continue
                holder_grasp = self.table.postures[holder_pid].grasp(R)
                for turn_R in REORIENTATIONS:
                    R2 = turn_R @ R
                    r2 = rotation_index(R2)
                    for h2 in self.table.lookup(1 - mover, R2, holder_grasp):
                        if r2 == r and h2 != holder_pid:
                            continue
                        if not may_hold_alone(self.table.postures[h2], cell.gripper.solo_hold_layers):
                            continue
                        for m2 in self._partners(h2, mover):
                            v = self.index.get((r2, m2, h2) if mover == 0 else (r2, h2, m2))
                            if v is None or v == u:
                                continue
                            edges.append(self._edge(u, v, mover, (a, b)[mover], m2, holder_pid, h2))
        return edges

    def _partners(self, holder: int, mover: int) -> list[int]:
        ok = self.table.pair_ok[holder]
        return [int(i) for i in np.flatnonzero(ok) if self.table.postures[i].arm == mover]

    def _edge(self, u, v, mover, m1, m2, h1, h2) -> Edge:
        P = self.table.postures
        c = self.costs
        T = self._times
        Q, PRE, HOME = 2 * m1, 2 * m1 + 1, 2 * len(P) + mover
        Q2, PRE2 = 2 * m2, 2 * m2 + 1
        fixed = c.release_s + c.grasp_s + T[Q, PRE] + T[PRE2, Q2]
        if h1 == h2:
            move = T[PRE, PRE2]
            straight = self._transit_free(mover, P[m1].pregrasp, P[m2].pregrasp, h1)
            if not straight:  # the way the motion planner tries next: through home
                home = self.table.cell.arms[mover].home
                move = T[PRE, HOME] + T[HOME, PRE2]
                straight = self._transit_free(mover, P[m1].pregrasp, home, h1) and self._transit_free(
                    mover, home, P[m2].pregrasp, h1
                )
        else:
            home = self.table.cell.arms[mover].home
            move = T[PRE, HOME] + T[2 * h1, 2 * h2] + T[HOME, PRE2]
            straight = (
                self._transit_free(mover, P[m1].pregrasp, home, h1)
                and self._transit_free(mover, home, P[m2].pregrasp, h2)
                and self._carry_free(1 - mover, P[h1].q, P[h2].q)
            )
        return Edge(u, v, mover, h1 != h2, float(fixed + move + (0.0 if straight else DETOUR_S)), straight)

    def _time_matrix(self) -> np.ndarray:
        """Move times between every posture's grasp and pre-grasp joint vectors
        and each arm's home (rows/columns 2·pid, 2·pid+1, then the homes)."""
        P = self.table.postures
        arms = self.table.cell.arms
        points = [x for p in P for x in (p.q, p.pregrasp)] + [a.home for a in arms]
        owner = [p.arm for p in P for _ in (0, 1)] + [0, 1]
        X, own = np.array(points), np.array(owner)
        T = np.full((len(points), len(points)), np.inf)
        for k, arm in enumerate(arms):
            idx = np.flatnonzero(own == k)
            lim = arm.robot.limits
            dq = X[idx][:, None, :] - X[idx][None, :, :]
            times = self.costs.move_time(dq.reshape(-1, X.shape[1]), lim.velocity, lim.acceleration)
            T[np.ix_(idx, idx)] = times.reshape(len(idx), len(idx))
        return T

    def _transit_free(self, mover: int, q0, q1, holder_pid: int) -> bool:
        """Straight joint line of the free arm, clear of the holding arm, cube and table."""
        holder = self.table.postures[holder_pid].q
        scene = Scene(mover, holder, self.table.cell.handling_point, None, False)
        return self._segment(scene, q0, q1)

    def _carry_free(self, holder: int, q0, q1) -> bool:
        """The holding arm turning the cube in the hand, the other arm at home."""
        return self._segment(Scene(holder, None, None, q0, True), q0, q1)

    def _segment(self, scene: Scene, q0, q1) -> bool:
        key = (
            scene.mover,
            None if scene.other_q is None else scene.other_q.tobytes(),
            scene.carried_from is not None,
            q0.tobytes(),
            q1.tobytes(),
        )
        if key not in self._transit_cache:
            self._transit_cache[key] = self.motions.segment_valid(scene, q0, q1)
        return self._transit_cache[key]

    # -- cheapest regrasps to every turn-ready hold ------------------------
    def _to_targets(self, cached=None):
        """Cheapest regrasp cost from every node to every turn-ready node
        (Dijkstra on the reversed graph from each of them) and the next node
        on the way; `cached` = (dist, succ) read from disk."""
        n = len(self.nodes)
        best: dict[tuple[int, int], float] = {}
        for e in self.edges:
            if e.cost < best.get((e.source, e.target), np.inf):
                best[(e.source, e.target)] = e.cost
        self.edge_at = {(e.source, e.target): e for e in self.edges if e.cost == best[(e.source, e.target)]}
        self.targets = np.array(
            sorted({n_ for n_ in range(n) for f in FACES if self.ready_for(n_, f) is not None}), dtype=int
        )
        self.target_slot = {int(t): k for k, t in enumerate(self.targets)}
        if cached is not None:
            return cached
        src, dst = zip(*best) if best else ((), ())
        reverse = csr_matrix((list(best.values()), (dst, src)), shape=(n, n))
        dist, succ = dijkstra(reverse, directed=True, indices=self.targets, return_predecessors=True)
        return dist.astype(np.float32), succ.astype(np.int32)

    def cost_to(self, targets: np.ndarray) -> np.ndarray:
        """nodes × len(targets): cheapest regrasp seconds from each node to each target."""
        return self.dist_to[[self.target_slot[int(t)] for t in targets]].T

    def path(self, u: int, v: int) -> list[Edge]:
        """The cheapest regrasp sequence from node u to the turn-ready node v."""
        if u == v:
            return []
        k = self.target_slot[v]
        if not np.isfinite(self.dist_to[k, u]):
            raise ValueError(f"node {v} cannot be reached from node {u}")
        out = []
        while u != v:
            w = int(self.succ[k, u])
            out.append(self.edge_at[(u, w)])
            u = w
        return out


def may_hold_alone(p: Posture, solo_hold_layers: int) -> bool:
    """A sideways hold (approach and jaws horizontal: the weight turns the
    cube about the jaw line) needs solo_hold_layers; any other hold may
    carry the cube alone."""
    sideways = AXES[p.approach][2] == 0 and AXES[p.jaw][2] == 0
    return p.depth >= solo_hold_layers or not sideways


def _axis(v: np.ndarray) -> int:
    for i, a in enumerate(AXES):
        if np.array_equal(a, v):
            return i
    raise ValueError(v)
