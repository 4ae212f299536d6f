"""Run a Rubik plan in the simulated cell through the agents, and say what came of it.

The system (in one process, lock-stepped with simulation time, so a run is
repeatable): the stock MP sequencing the plan (agents.skill_mp), one stock
skill ECP per arm (agents.skill_ecp), one EDP per arm on the cell's MuJoCo
world (execute.edp), and the cube camera VSP (vision.vsp) that the MP asks,
at the plan's Localize step, whether the cube is as the plan expects. The plan's steps become SkillOrders carrying what each
skill needs: its joint path, the grip force of its position–force
specification, the compliant axes of a Hold. After the run the cube's
state is read from the simulated cubies (ground truth the controller never
sees) and compared with solved.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from ...agents import Agent, Role, System
from ...agents.messages import SkillOrder
from ...agents.skill_ecp import skill_ecp
from ...agents.skill_mp import CubeExpectation, PlanStep, plan_sequencer
from ...core import Status
from ...cube import Cube
from ...sim import puzzle_cube as pc
from ...sim.gripper import TAXEL_PITCH
from ..cell import Cell
from ..costs import CostModel
from ..params import GraspParams, params_from_dict
from ..planfile import planned_cube_position
from .edp import cell_edp
from .world import CellWorld

CYCLE = 0.002  # s: every agent's period and the world's step
# Where the pads' tactile contact begins past the cube's face: the cubies' chamfer (their flat faces
# start that far in) and half a taxel (a taxel reads pressed from its centre).
CONTACT_PAST_FACE = pc.CHAMFER + TAXEL_PITCH / 2
# m the cameras may find the cube's centre from where the plan expects it: Localize's pose target
# (2 mm; it measures within 0.25 mm, benchmarks/rubik_vision.py). Further off, the cube has moved.
MOVED_TOLERANCE = 0.002
VISION = "vision"  # the cube camera VSP's name
# s the MP waits for the cameras' answer: up to three looks of six views, rendered in software GL
# on a thread beside the control loop, took up to about 10 s on a loaded 2-core machine
LOOK_TIMEOUT = 30.0


class RunStatus(Status):
    SOLVED = "solved"  # every step done, the simulated cube reads solved
    UNSOLVED = "unsolved"  # every step done, but the cube is not solved
    FAILED = "failed"  # a step failed or was interrupted; the arms hold
    TIMED_OUT = "timed_out"  # the plan did not finish in the time allowed

    @classmethod
    def successes(cls) -> frozenset[Status]:
        return frozenset({cls.SOLVED})


@dataclass(frozen=True)
class StepRecord:
    index: int
    skill: str
    arm: int | None
    planned_start: float
    planned_duration: float
    started: float | None  # s of simulated time, when the MP first sent it
    ended: float | None  # when its report arrived
    status: str  # done, failed, interrupted, or "not run"
    detail: str
    values: dict = field(default_factory=dict)  # what the ECP measured: peak wrist force (N), torque
    # (N·m), tactile slip (mm)

    @property
    def executed_duration(self) -> float | None:
        return None if self.started is None or self.ended is None else self.ended - self.started


@dataclass(frozen=True)
class RunResult:
    status: RunStatus
    reason: str
    steps: tuple[StepRecord, ...]
    initial_facelets: str
    final_facelets: str  # read from the simulated cubies after the run
    aligned: bool
    planned_duration: float
    sim_time: float
    wall_time: float

    @property
    def solved(self) -> bool:
        return self.status is RunStatus.SOLVED

    @property
    def regrasps(self) -> int:
        """Grasps done again because the pads felt the cube at the wrong depth (the run's retries)."""
        return int(sum(s.values.get("regrasps", 0.0) for s in self.steps))

    def to_dict(self) -> dict:
        return {
            "status": self.status.value,
            "reason": self.reason,
            "solved": self.solved,
            "initial_facelets": self.initial_facelets,
            "final_facelets": self.final_facelets,
            "aligned": self.aligned,
            "planned_duration_s": round(self.planned_duration, 3),
            "executed_duration_s": round(self.sim_time, 3),
            "wall_time_s": round(self.wall_time, 3),
            "regrasps": self.regrasps,
            "steps": [
                {
                    "index": s.index,
                    "skill": s.skill,
                    "arm": s.arm,
                    "planned_start_s": round(s.planned_start, 3),
                    "planned_duration_s": round(s.planned_duration, 3),
                    "started_s": None if s.started is None else round(s.started, 3),
                    "executed_duration_s": None if s.executed_duration is None else round(s.executed_duration, 3),
                    "status": s.status,
                    "detail": s.detail,
                    **s.values,
                }
                for s in self.steps
            ],
        }


def contact_edge(cell: Cell, layers: int) -> float:
    """m from the palm along the tool's z where a grasp holding `layers` layers should feel the cube:
    the planner puts the fingertips tip_gap short of the gripped layers' boundary (rubik.postures)."""
    g = cell.gripper
    return g.finger_length - layers * cell.cube_size / 3 + g.tip_gap + CONTACT_PAST_FACE


def orders(plan: dict, cell: Cell) -> list[PlanStep]:
    """The plan's steps as the MP's PlanSteps."""
    out = []
    for i, step in enumerate(plan["steps"]):
        path = step.get("path") or []
        if step["skill"] == "Turn" and path:
            path = [path[0], path[-1]]  # one straight wrist-roll move, as the planner timed it
        axes = step["control"].get("axes") or []
        grip = next((value for axis, mode, value in axes if axis == "x" and mode == "force"), 0.0)
        compliant = [axis for axis, mode, _ in axes if mode == "force"] if step["skill"] == "Hold" else []
        timeout = LOOK_TIMEOUT if step["skill"] == "Localize" else 2.0 * step["duration"] + 2.0
        params = params_from_dict(step["skill"], step.get("params") or {})
        edge = contact_edge(cell, params.grasp.depth) if isinstance(params, GraspParams) and params.grasp else 0.0
        order = SkillOrder(i, step["skill"], [list(map(float, q)) for q in path], float(grip), compliant, timeout, edge)
        out.append(
            PlanStep(
                order,
                step["arm"],
                float(step["start"]),
                float(step["duration"]),
                _expectation(plan, cell) if step["skill"] == "Localize" else None,
            )
        )
    return out


def _expectation(plan: dict, cell: Cell) -> CubeExpectation:
    """What the plan's Localize must see: its cube, where it expects it (the cell's stand for a plan
    that does not say)."""
    x, y, z = (float(v) for v in planned_cube_position(plan) or cell.stand.tolist())
    return CubeExpectation(plan["facelets"], (x, y, z), MOVED_TOLERANCE)


def build_system(
    plan: dict,
    cell: Cell,
    costs: CostModel = CostModel(),
    world: CellWorld | None = None,
    vision: VisionSettings | None = None,
) -> tuple[System, CellWorld]:
    """The agents on `world` (by default a fresh cell with the cube where and as the plan expects
    it); `vision`: the cube camera's lighting and noise (default bright, σ 4)."""
    from ...vision.vsp import cube_camera_vsp

    world = world or CellWorld.build(cell, plan["facelets"], cube_offset=planned_offset(plan, cell))
    vision = vision or VisionSettings()
    names = [arm.name for arm in cell.arms]
    ecps = {i: f"ecp_{n}" for i, n in enumerate(names)}
    edps = {i: f"edp_{n}" for i, n in enumerate(names)}
    open_gap = 2 * world.grippers[0].fingers.open_half_gap
    agents = [
        Agent(
            "mp",
            Role.MP,
            plan_sequencer(orders(plan, cell), ecps, [*ecps.values(), *edps.values(), VISION], vision=VISION),
            period=CYCLE,
        ),
        Agent(VISION, Role.VSP, cube_camera_vsp(VISION, world, vision.lighting, vision.noise), period=CYCLE),
    ]
    for i, arm in enumerate(cell.arms):
        limits = arm.robot.limits
        agents.append(
            Agent(
                ecps[i],
                Role.ECP,
                skill_ecp(
                    ecps[i],
                    edps[i],
                    (limits.velocity * costs.speed).tolist(),
                    (limits.acceleration * costs.acceleration).tolist(),
                    open_gap,
                ),
                period=CYCLE,
            )
        )
    agents += [
        Agent(edps[i], Role.EDP, cell_edp(edps[i], i, world, ecp=ecps[i]), period=CYCLE) for i in range(len(names))
    ]
    # the run's result comes from the MP's record and the simulation; the log keeps switches and faults
    return System(agents, cycle=CYCLE, worlds=[world], log_messages=False), world


@dataclass(frozen=True)
class VisionSettings:
    """How the simulated cameras see: a lighting of vision.LIGHTINGS and sensor noise (grey levels, σ)."""

    lighting: str = "bright"
    noise: float = 4.0

    def __post_init__(self):
        from ...vision import LIGHTINGS

        if self.lighting not in LIGHTINGS:
            raise ValueError(f"lighting: {self.lighting!r} is not one of {', '.join(LIGHTINGS)}")
        if not 0 <= self.noise <= 100:
            raise ValueError(f"noise: {self.noise} is not between 0 and 100 grey levels")

    def look(self, world: CellWorld):
        """Localize on `world`'s cameras with these settings: (frames, LocalizeResult)."""
        from ...vision import LIGHTINGS, see

        return see(world, lighting=LIGHTINGS[self.lighting], noise=self.noise)


def resting_place(pose, cell: Cell) -> list[float]:
    """Where to plan for a cube Localize found at `pose` (^wT_o): its seen x and y, and the stand's
    height, since the cube rests on the stand. The camera's height estimate is off by about
    0.1 mm, and a centre planned that much low puts the cube's corners into the table top."""
    return [float(pose[0, 3]), float(pose[1, 3]), float(cell.stand[2])]


def planned_offset(plan: dict, cell: Cell) -> tuple[float, float]:
    """m (x, y) from the cell's stand to where the plan expects the cube."""
    position = planned_cube_position(plan)
    return (0.0, 0.0) if position is None else (position[0] - cell.stand[0], position[1] - cell.stand[1])


def execute(
    plan: dict,
    cell: Cell,
    progress=None,
    time_limit: float | None = None,
    world: CellWorld | None = None,
    observe=None,
    vision: VisionSettings | None = None,
) -> RunResult:
    """Run the plan to its end (or its first failure, or the time limit: 1.5× the planned time plus
    10 s unless given) on `world` (a fresh cell unless given: one may bring a cube knocked out
    of line, say); `progress(sim_time, step_index)` is called about every simulated second, and
    `observe(world)` (a test's or a recorder's view of the simulation) every physics step."""
    started = time.perf_counter()
    system, world = build_system(plan, cell, world=world, vision=vision)
    steps = orders(plan, cell)
    planned = max((s.start + s.duration for s in steps), default=0.0)
    limit = 1.5 * planned + 10.0 if time_limit is None else time_limit
    mp = system.agents["mp"]

    def finished(_) -> bool:
        return mp.current is not None and mp.current.name in ("finished", "safe")

    def watch(model, data):
        observe(world)

    if observe is not None:  # for this run only: the world may run further plans
        world.scene.add_servo(watch)
    system.start()
    try:
        while system.now < limit and not finished(system):
            system.run(1.0, until=finished)
            if progress is not None:
                progress(system.now, mp.ctx.memory.get("group", 0))
    finally:
        system.stop()
        if observe is not None:
            world.scene.remove_servo(watch)
    return finish_result(plan, steps, mp, world, finished(system), planned, system.now, time.perf_counter() - started)


def finish_result(plan, steps, mp, world, finished, planned, sim_time, wall, origin: float = 0.0) -> RunResult:
    """The run's result from the MP's record and the simulated cube; `origin` is the MP's clock at
    the plan's time 0 (0 in-process; over Zenoh the clock is the host's)."""
    memory = mp.ctx.memory
    results, values, sent = memory.get("results", {}), memory.get("values", {}), memory.get("sent", {})
    unfinished: tuple[None, str, str] = (None, "interrupted", "sent, but the run stopped before it reported")

    def since(t: float | None) -> float | None:
        return None if t is None else t - origin

    def outcome(i: int) -> tuple[float | None, float | None, str, str]:
        if i in results:
            started, ended, status, detail = results[i]
            return since(started), since(ended), status, detail
        return (since(sent[("first", i)]), *unfinished) if ("first", i) in sent else (None, None, "not run", "")

    records = tuple(
        StepRecord(i, s.order.skill, s.arm, s.start, s.duration, *outcome(i), values.get(i, {}))
        for i, s in enumerate(steps)
    )
    reading = world.read_cube()
    solved = reading.facelets == Cube.from_moves("").facelets and reading.aligned
    if not finished:
        status, reason = RunStatus.TIMED_OUT, f"the plan did not finish in {sim_time:.1f} s of simulated time"
    elif mp.current.name == "safe":
        status, reason = RunStatus.FAILED, mp.ctx.memory.get("why", "?")
    elif solved:
        status, reason = RunStatus.SOLVED, "every step done; the simulated cube reads solved"
    else:
        status, reason = (
            RunStatus.UNSOLVED,
            (
                "every step done, but the simulated cube reads "
                f"{reading.facelets}"
                + ("" if reading.aligned else f" (layers {reading.misaligned_layers} out of line)")
            ),
        )
    return RunResult(
        status, reason, records, plan["facelets"], reading.facelets, reading.aligned, planned, sim_time, wall
    )


__all__ = [
    "RunResult",
    "RunStatus",
    "StepRecord",
    "VisionSettings",
    "build_system",
    "execute",
    "finish_result",
    "orders",
    "planned_offset",
    "resting_place",
]
