"""From a chosen turn sequence on the grasp graph to a timed skill plan.

Every symbolic step gets its joint waypoints (from the posture table), and
every motion becomes a collision-free path (motion.py); durations come from
the same cost model the search used, applied to the realised paths.
Steps run one after another, except that during each Turn the other arm's
Hold runs in parallel: it holds its layers (one, or the two, whichever arm
turns) under position–force control and yields to the turning gripper (the
compensating motions of the seed). The notes say which.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from manipla.skills import SkillPlan, SkillStep, position, position_force

from .cell import Cell
from .graph import Edge, GraspGraph
from .motion import MotionError, MotionPlanner, Scene
from .orientation import ROTATIONS
from .params import (
    GraspParams,
    HoldParams,
    LocalizeParams,
    ReachParams,
    ReleaseParams,
    TransferParams,
    TurnParams,
)
from .sequencer import Sequence
from .stand import StandPose


def localize_params(cell: Cell) -> LocalizeParams:
    """The Localize step's parameters: the cameras, and where the plan expects the cube's centre
    (m, world): the executive compares what the cameras see with this before it acts."""
    x, y, z = (round(float(v), 6) for v in cell.stand)
    return LocalizeParams("fixed", (x, y, z))


@dataclass
class Expansion:
    graph: GraspGraph
    motions: MotionPlanner
    cell: Cell  # the graph's cell with the cube where this plan finds it
    realise: bool = True
    plan: SkillPlan = field(default_factory=SkillPlan)
    q: list = field(default_factory=list)  # current joints per arm
    clock: float = 0.0

    def __post_init__(self):
        self.q = [a.home.copy() for a in self.cell.arms]

    # -- step helpers --------------------------------------------------------
    def _add(self, skill, arm, params, control, duration, path=None, note="", parallel=False):
        start = self.plan.steps[-1].start if parallel else self.clock
        self.plan.steps.append(SkillStep(skill, arm, params, control, start, duration, path, note))
        self.clock = max(self.clock, start + duration)

    def _move(self, skill, arm, params, waypoints, scene: Scene, note="", slide_off: bool = False):
        """A motion through `waypoints`; with `slide_off` its first leg is the jaws sliding off the
        cube along the tool's axis, checked against the table and the other arm but not the cube
        they leave (an arm stopped part way through a turn stands closer to it than the clearance)."""
        if slide_off:
            leg = Scene(scene.mover, scene.other_q, None, None, False)
            if not self.motions.segment_valid(leg, waypoints[0], waypoints[1]):
                raise MotionError(
                    f"arm {arm} cannot slide its jaws off the cube: the table or the other arm is in the way"
                )
            path = np.vstack([waypoints[0], self.motions.connect(scene, waypoints[1:])])
        else:
            path = self.motions.connect(scene, waypoints) if self.realise else np.array(waypoints)
        lim = self.cell.arms[arm].robot.limits
        self._add(
            skill, arm, params, position(), self.graph.costs.path_time(path, lim.velocity, lim.acceleration), path, note
        )
        self.q[arm] = np.array(path[-1])

    def _grasp(self, arm, grasp):
        self._add(
            "Grasp", arm, GraspParams(grasp), position_force("gripper", x=("force", 20.0)), self.graph.costs.grasp_s
        )

    def _release(self, arm):
        self._add("Release", arm, ReleaseParams(), position(), self.graph.costs.release_s)

    # -- phases --------------------------------------------------------------
    def pick(self, pick: StandPose, node: int):
        g, cell = self.graph, self.cell
        r, a, b = g.nodes[node]
        X, Y = pick.arm, 1 - pick.arm
        pX, pY = g.table.postures[(a, b)[X]], g.table.postures[(a, b)[Y]]
        grasp = pick.grasp()
        self._add(
            "Localize",
            None,
            localize_params(cell),
            position(),
            g.costs.localize_s,
            note="the cameras find the cube where the plan expects it, in the state it was planned for",
        )
        self._move(
            "Reach",
            X,
            ReachParams(grasp),
            [self.q[X], pick.pregrasp, pick.q],
            Scene(X, self.q[Y], cell.stand, None, False),
        )
        self._grasp(X, grasp)
        self._move(
            "Transfer",
            X,
            TransferParams(r, "hands"),
            [pick.q, pick.pregrasp, pX.q],
            Scene(X, self.q[Y], None, pick.q, True),
            note="to the handling point",
        )
        gY = pY.grasp(ROTATIONS[r])
        self._move(
            "Reach",
            Y,
            ReachParams(gY),
            [self.q[Y], pY.pregrasp, pY.q],
            Scene(Y, self.q[X], cell.handling_point, None, False),
        )
        self._grasp(Y, gY)

    def regrasp(self, edge: Edge):
        g, cell = self.graph, self.cell
        P = g.table.postures
        X, Y = edge.mover, 1 - edge.mover
        r2, a2, b2 = g.nodes[edge.target]
        pX1 = P[(g.nodes[edge.source][1], g.nodes[edge.source][2])[X]]
        pX2, pY2 = P[(a2, b2)[X]], P[(a2, b2)[Y]]
        grasp = pX2.grasp(ROTATIONS[r2])
        self._release(X)
        if edge.reorient:
            home = cell.arms[X].home
            self._move(
                "Reach",
                X,
                ReachParams(None),
                [self.q[X], pX1.pregrasp, home],
                Scene(X, self.q[Y], cell.handling_point, None, False),
                note="out of the way",
            )
            self._move(
                "Transfer",
                Y,
                TransferParams(r2, "hands"),
                [self.q[Y], pY2.q],
                Scene(Y, self.q[X], None, self.q[Y], True),
                note="turn the cube in the hand",
            )
            waypoints = [self.q[X], pX2.pregrasp, pX2.q]
        else:
            waypoints = [self.q[X], pX1.pregrasp, pX2.pregrasp, pX2.q]
        self._move("Reach", X, ReachParams(grasp), waypoints, Scene(X, self.q[Y], cell.handling_point, None, False))
        self._grasp(X, grasp)

    def turn(self, step, face: str):
        g = self.graph
        turner, holder = step.turner, 1 - step.turner
        q0 = self.q[turner]
        q1 = q0.copy()
        q1[-1] += step.dq6
        lim = self.cell.arms[turner].robot.limits
        seconds = (
            float(g.costs.move_time(np.array([[step.dq6]]), lim.velocity[-1:], lim.acceleration[-1:])[0])
            + g.costs.turn_settle_s
        )
        n = max(2, int(np.ceil(abs(step.dq6) / 0.05)) + 1)
        path = q0 + np.linspace(0, 1, n)[:, None] * (q1 - q0)
        turning, holding = g.grasps(step.node_before)[turner], g.grasps(step.node_before)[holder]
        what = (
            ""
            if turning.face == face
            else f", turning {turning.face}'s two layers (the same as {face} against the rest)"
        )
        self._add(
            "Turn",
            turner,
            TurnParams(face, step.quarters, step.move),
            position_force("cube", x=("force", 0.0), y=("force", 0.0), rz=("velocity", 1.0)),
            seconds,
            path,
            note=f"{step.move}: wrist roll {np.degrees(step.dq6):+.0f}°{what}",
        )
        # The holder takes the turning torque: stiff about the turning axis (rz) and along it (z), compliant
        # (zero force) in translation across it and in tilt, so the two arms do not fight through the cube.
        self._add(
            "Hold",
            holder,
            HoldParams(face),
            position_force("gripper", x=("force", 0.0), y=("force", 0.0), rx=("force", 0.0), ry=("force", 0.0)),
            seconds,
            None,
            note=f"holds {_layers(holding.depth)} ({holding.name}): stiff about the turning axis, compliant across it",
            parallel=True,
        )
        self.q[turner] = q1

    def place(self, node: int, put_back: list) -> bool:
        """Release one arm; the other puts the cube on its stand, lets go, goes
        home. Each option is tried in turn; False if none has a free path."""
        for option in put_back:
            saved = (len(self.plan.steps), [q.copy() for q in self.q], self.clock)
            try:
                self._place(node, *option)
                return True
            except MotionError:
                del self.plan.steps[saved[0] :]
                self.q, self.clock = saved[1], saved[2]
        return False

    def _place(self, node: int, placer: int, pose: StandPose, r_end: int) -> None:
        r, a, b = self.graph.nodes[node]
        other = 1 - placer
        self.put_on_stand(placer, pose, r_end, self.graph.table.postures[(a, b)[other]].pregrasp)

    def put_on_stand(
        self,
        placer: int,
        pose: StandPose,
        r_end: int,
        other_retreat: np.ndarray | None,
        slide_off: bool = False,
        grasped_at: np.ndarray | None = None,
    ) -> None:
        """The other arm lets go (when it holds: `other_retreat` is where it backs off to, its jaws
        sliding off the cube with `slide_off`) and goes home; `placer` carries the cube onto its
        stand at `pose` (the cube where its grasp made at joints `grasped_at` holds it: by default
        where the placer stands), lets go and goes home. Raises MotionError when a motion has no
        free path."""
        cell = self.cell
        other = 1 - placer
        if other_retreat is not None:
            self._release(other)
        waypoints = [self.q[other]] + ([] if other_retreat is None else [other_retreat]) + [cell.arms[other].home]
        self._move(
            "Reach",
            other,
            ReachParams(None),
            waypoints,
            Scene(other, self.q[placer], cell.handling_point, None, False),
            note="home",
            slide_off=slide_off and other_retreat is not None,
        )
        self._move(
            "Transfer",
            placer,
            TransferParams(r_end, "stand"),
            [self.q[placer], pose.pregrasp, pose.q],
            Scene(placer, self.q[other], None, self.q[placer] if grasped_at is None else grasped_at, True),
            note="back on the stand",
        )
        self._release(placer)
        self._move(
            "Reach",
            placer,
            ReachParams(None),
            [self.q[placer], pose.pregrasp, cell.arms[placer].home],
            Scene(placer, self.q[other], cell.stand, None, False),
            note="home",
        )

    def let_go_on_stand(self, holding: tuple[bool, bool]) -> None:
        """With the cube on its stand: every arm opens its fingers (one that does not hold the
        cube may have closed on nothing) and goes home, the one that holds it last, so the
        other is out of its way."""
        cell = self.cell
        for arm in sorted(range(len(cell.arms)), key=lambda i: holding[i]):
            self._release(arm)
            if not np.allclose(self.q[arm], cell.arms[arm].home):
                self._move(
                    "Reach",
                    arm,
                    ReachParams(None),
                    [self.q[arm], cell.arms[arm].home],
                    Scene(arm, self.q[1 - arm], cell.stand, None, False),
                    note="home",
                )

    def run(self, sequence: Sequence, pick: StandPose, put_back: list) -> tuple[SkillPlan, bool]:
        """The whole plan, and whether the cube was put back on its stand."""
        self.pick(pick, sequence.start)
        for step in sequence.steps:
            for edge in self.graph.path(step.regrasp_from, step.node_before):
                self.regrasp(edge)
            self.turn(step, step.move.face)
        last = sequence.steps[-1].node_after if sequence.steps else sequence.start
        return self.plan, self.place(last, put_back)


def _layers(depth: int) -> str:
    return "one layer" if depth == 1 else "the two layers"
