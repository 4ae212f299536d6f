"""Cheapest execution of a face-turn sequence on the grasp-state graph.

For a solution m1…mn, a dynamic programme over layers of grasp states: the
cost to have done k turns and hold the cube in state s. Between turns the
hold may change by any cheapest regrasp sequence (the graph's all-pairs
costs); a turn needs the one-layer/two-layer hold on its face's axis, and
either arm may be the one that turns (the other compensates by holding):
turning the holder of the two layers turns the face just the same and
rotates the whole cube instead — the face/two-layer equivalence. Half turns
may go either way, whichever the wrist-roll limits allow.

The fixed policy (the benchmark baseline, after the seed's controller):
fixed roles — one arm always holds the two layers, the other always grips
the face to turn and turns it — half turns always clockwise, and each hold
chosen for the next turn only (the cheapest regrasps from where it is).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from manipla.cube import Move, Moves

from .graph import GraspGraph
from .orientation import FACES, turn_quarters

QUARTER_OPTIONS = {1: (-1,), 3: (1,), 2: (-2, 2)}


@dataclass(frozen=True)
class TurnStep:
    move: Move
    node_before: int  # the hold the turn starts from (after regrasps)
    node_after: int
    turner: int  # arm whose wrist roll turns
    quarters: int  # layer rotation about the face's outward normal
    dq6: float
    regrasp_from: int  # hold before the regrasps that prepare this turn


@dataclass(frozen=True)
class Sequence:
    moves: Moves
    cost: float  # estimated seconds, from both arms at home (pick included) to the last turn
    steps: tuple[TurnStep, ...]
    start: int

    def regrasps(self, graph: GraspGraph) -> int:
        return sum(len(graph.path(s.regrasp_from, s.node_before)) for s in self.steps)


class Sequencer:
    """Turn tables of one graph, reused for every solution evaluated."""

    def __init__(self, graph: GraspGraph):
        self.graph = graph
        self.ready = {
            f: np.array([n for n in range(len(graph.nodes)) if graph.ready_for(n, f) is not None]) for f in FACES
        }
        self._turns: dict = {}
        lim = [a.robot.limits for a in graph.table.cell.arms]
        self._roll = [(l.velocity[-1:], l.acceleration[-1:]) for l in lim]

    def turns(self, move: Move):
        """All (ready node, turner, quarters, next node, Δq6, seconds) of a move."""
        if move not in self._turns:
            face, power = move.face, move.power
            g, out = self.graph, []
            for m in self.ready[face]:
                for turner in (0, 1):
                    for quarters in QUARTER_OPTIONS[power]:
                        result = g.turn(int(m), face, quarters, turner)
                        if result is not None:
                            out.append(
                                (int(m), turner, quarters, result[0], result[1], self._turn_time(turner, result[1]))
                            )
            self._turns[move] = out
        return self._turns[move]

    def _turn_time(self, turner: int, dq6: float) -> float:
        """s of a turn: the wrist roll dq6 under the roll joint's limits, then the settling time
        (one of a few values: worked out once each)."""
        key = ("time", turner, dq6)
        if key not in self._turns:
            v, a = self._roll[turner]
            g = self.graph
            self._turns[key] = float(g.costs.move_time(np.array([[dq6]]), v, a)[0]) + g.costs.turn_settle_s
        return self._turns[key]

    def _turn_arrays(self, move: Move):
        if ("arrays", move) not in self._turns:
            opts = self.turns(move)
            ready = np.array(sorted({o[0] for o in opts}), dtype=int)
            slot = {m: i for i, m in enumerate(ready)}
            self._turns[("arrays", move)] = (
                ready,
                np.array([slot[o[0]] for o in opts], dtype=int),
                np.array([o[3] for o in opts], dtype=int),
                np.array([o[5] for o in opts]),
                np.ascontiguousarray(self.graph.cost_to(ready), dtype=np.float64),
            )
        return self._turns[("arrays", move)]

    def best(self, moves: Moves, start_cost: np.ndarray) -> Sequence | None:
        """Exact DP: least estimated time over all holds, turners and directions."""
        g = self.graph
        V = start_cost.astype(np.float64)
        back = []
        for move in moves:
            if not self.turns(move):
                return None
            ready, slot, target, seconds, to_ready = self._turn_arrays(move)
            live = np.flatnonzero(np.isfinite(V))
            if not live.size:
                return None
            through = V[live, None] + to_ready[live]
            best_row = through.argmin(axis=0)
            arrive = live[best_row]
            reach = through[best_row, np.arange(len(ready))]
            cost = reach[slot] + seconds
            order = np.lexsort((cost, target))  # by target, cheapest first
            first = order[np.r_[True, target[order][1:] != target[order][:-1]]]
            V = np.full(len(g.nodes), np.inf)
            V[target[first]] = cost[first]
            back.append((move, {int(target[k]): (k, int(arrive[slot[k]])) for k in first}))
        end = int(np.argmin(V))
        if not np.isfinite(V[end]):
            return None
        steps, node = [], end
        for move, choice in reversed(back):
            k, came_from = choice[node]
            m, turner, quarters, v, dq6, _ = self.turns(move)[k]
            steps.append(TurnStep(move, m, v, turner, quarters, dq6, came_from))
            node = came_from
        return Sequence(tuple(moves), float(V[end]), tuple(reversed(steps)), node)

    def fixed_policy(self, moves: Moves, start_cost: np.ndarray, turner: int = 1) -> Sequence | None:
        """Fixed roles (`turner` grips and turns the face), clockwise half
        turns, each hold chosen for the next turn only."""
        g = self.graph
        node = int(np.argmin(start_cost))
        total, steps, start = float(start_cost[node]), [], node
        for move in moves:
            face, quarters = move.face, turn_quarters(move.power)
            options = [o for o in self.turns(move) if o[2] == quarters and o[1] == turner == g.ready_for(o[0], face)]
            if not options:
                return None
            regrasp = g.cost_to(np.array([o[0] for o in options]))[node]
            k = int(np.argmin(regrasp + np.array([o[5] for o in options])))
            m, _, q, v, dq6, t = options[k]
            if not np.isfinite(regrasp[k]):
                return None
            total += float(regrasp[k]) + t
            steps.append(TurnStep(move, m, v, turner, q, dq6, node))
            node = v
        return Sequence(tuple(moves), total, tuple(steps), start)
