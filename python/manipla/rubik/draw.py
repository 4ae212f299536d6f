"""Pictures of the cell and of the grasp enumeration (matplotlib, PNG or SVG).

``draw_moments``: the two arms, the table and the cube with its stickers at
chosen moments of a plan (each moment = the start of one skill step), the
arms' joints and the cube's state replayed from the plan file itself.
``draw_grasps``: the 8 grasp configurations of every face, as the SVG of
show.py but rendered by matplotlib, for the docs. ``draw_animation``: an
animated GIF of the plan (or a stretch of it), sped up, layers turning in
the grippers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from manipla.cube import Cube
from manipla.robots import Workspaces
from manipla.skills import replay
from manipla.skills.plan import SkillStep

from .cell import Cell
from .collision import arm_capsules
from .domain import SKILLS, CubeWorld
from .orientation import _POSITIONS, _STICKER_NORMALS, NORMALS as NORMALS_GRID, ROTATIONS
from .planfile import skills_from_dict

_KINEMATICS = Workspaces()  # the drawing's own kinematics workspaces

STICKER = {"U": "#f5f5f5", "R": "#c62828", "F": "#2e7d32", "D": "#fdd835", "L": "#ef6c00", "B": "#1565c0"}
ARM_COLOURS = ("#455a64", "#6d4c41")


def _state_at(data: dict, cell: Cell, index: int):
    """(joints of both arms, symbolic world) just before step `index`."""
    steps = skills_from_dict(data).steps
    q = [a.home.copy() for a in cell.arms]
    for s in steps[:index]:
        if s.path is not None and s.arm is not None:  # a step with a path has its arm
            q[s.arm] = np.asarray(s.path[-1])
    world = replay(
        steps[:index],
        SKILLS,
        CubeWorld(
            Cube.from_facelets(data["facelets"]).facelets, cube_size=cell.cube_size, jaw_width=cell.gripper.jaw_width
        ),
    )
    return q, world


def _draw_cube(ax, cell: Cell, world: CubeWorld):
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from manipla.robots.transforms import pose

    centre = cell.handling_point if world.place == "hands" else cell.stand
    quads, colours = _sticker_quads(cell, world, pose(centre, ROTATIONS[world.orientation]))
    ax.add_collection3d(Poly3DCollection(quads, facecolors=colours, edgecolors="k", linewidths=0.3))


def _draw_arm(ax, cell: Cell, k: int, q, scale: float = 90):
    caps = arm_capsules(cell, cell.arms[k], q)
    for a, b, r in zip(caps.a, caps.b, caps.radius):
        ax.plot(*zip(a, b), color=ARM_COLOURS[k], linewidth=max(1.0, r * scale), solid_capstyle="round")


def _frame_view(ax, centre, span: float, elev: float) -> None:
    """A cube-shaped view of half-width span around centre, axes hidden."""
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c - span, c + span)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=elev, azim=-60)
    ax.set_axis_off()


def _draw_table(ax, cell: Cell):
    c, h = cell.table_centre, cell.table_half
    x, y = np.meshgrid([c[0] - h[0], c[0] + h[0]], [c[1] - h[1], c[1] + h[1]])
    ax.plot_surface(x, y, np.full_like(x, c[2] + h[2]), color="#bcaaa4", alpha=0.5)


def draw_moments(data: dict, cell: Cell, path: str, moments: list[int] | None = None) -> None:
    """Top row: the whole cell; bottom row: close-up of the cube and grippers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = data["steps"]
    if moments is None:
        moments = _default_moments(steps)
    fig = plt.figure(figsize=(3.6 * len(moments), 7.0))
    for j, index in enumerate(moments):
        q, world = _state_at(data, cell, index)
        for row, span in enumerate((0.75, 0.09)):
            ax = fig.add_subplot(2, len(moments), row * len(moments) + j + 1, projection="3d")
            if row == 0:
                _draw_table(ax, cell)
            for k in (0, 1):
                _draw_arm(ax, cell, k, q[k], scale=90 if row == 0 else 700)
            _draw_cube(ax, cell, world)
            _frame_view(ax, cell.handling_point if world.place == "hands" else cell.stand, span, elev=22)
            if row == 0:
                s = steps[index]
                what = s["params"].get("move") or s.get("note") or ""
                ax.set_title(f"{s['start']:.0f} s: {s['skill']} {what}".strip(), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _default_moments(steps) -> list[int]:
    """The cube picked up, the first turn, a regrasp, the last turn."""
    turns = [i for i, s in enumerate(steps) if s["skill"] == "Turn"]
    if not turns:
        return [0]
    reaches = [i for i in range(turns[0] + 1, turns[-1]) if steps[i]["skill"] == "Grasp"]
    picked = next(i for i, s in enumerate(steps) if s["skill"] == "Transfer") + 1
    return [picked, turns[0], reaches[0] if reaches else turns[0], turns[-1]]


def draw_grasps(path: str) -> None:
    """6 rows (faces) × 8 columns (roll 0–270° × one or two layers): the face as
    seen from outside, the jaw pads (filled: the first finger) and the layers held."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from .grasps import Grasp
    from .show import _face_axes

    fig, axes = plt.subplots(6, 8, figsize=(10, 7.6))
    for row, face in enumerate("URFDLB"):
        right, down = _face_axes(face)
        for col in range(8):
            g = Grasp(face, col // 2, 1 + col % 2)
            ax = axes[row, col]
            ax.add_patch(Rectangle((0, 0), 3, 3, fill=True, color=STICKER[face], ec="k"))
            for k in (1, 2):
                ax.plot([k, k], [0, 3], color="k", lw=0.4)
                ax.plot([0, 3], [k, k], color="k", lw=0.4)
            jaw = g.jaw_axis()
            u, v = float(jaw @ right), -float(jaw @ down)
            for sign, fill in ((1, "#0d47a1"), (-1, "white")):
                cx, cy = 1.5 + sign * u * 1.75, 1.5 + sign * v * 1.75
                w, h = (0.3, 1.0) if abs(u) > 0.5 else (1.0, 0.3)
                ax.add_patch(Rectangle((cx - w / 2, cy - h / 2), w, h, color=fill, ec="#0d47a1"))
            for layer in range(3):
                ax.add_patch(Rectangle((3.6, 2 - layer), 0.3, 0.9, color="#e53935" if layer < g.depth else "#ddd"))
            ax.set_xlim(-0.5, 4.1)
            ax.set_ylim(-0.5, 3.5)
            ax.set_aspect("equal")
            ax.axis("off")
            if row == 0:
                ax.set_title(f"{g.roll * 90}°, {'F_f1' if g.depth == 1 else 'F_f2'}", fontsize=8)
        axes[row, 0].text(-1.4, 1.5, face, fontsize=14, va="center")
    fig.suptitle(
        "Grasp configurations: 8 per face (roll × layers held); face seen from outside, "
        "jaw pads (filled = first finger), layers held (red)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def steps_with_states(data: dict, cell: Cell):
    """Per moving step: (step, joints of both arms before it, world before, world after)."""
    steps = skills_from_dict(data).steps
    q = [a.home.copy() for a in cell.arms]
    world = CubeWorld(
        Cube.from_facelets(data["facelets"]).facelets, cube_size=cell.cube_size, jaw_width=cell.gripper.jaw_width
    )
    out = []
    for s in steps:
        after = replay([s], SKILLS, world)
        if s.skill != "Hold":
            out.append((s, [x.copy() for x in q], world, after))
        if s.path is not None and s.arm is not None:  # a step with a path has its arm
            q[s.arm] = np.asarray(s.path[-1])
        world = after
    return out


def along(path: np.ndarray, f: float) -> np.ndarray:
    """The point a fraction f along a piecewise-linear joint path (by joint distance)."""
    if len(path) == 1:
        return path[0]
    lengths = np.abs(np.diff(path, axis=0)).max(axis=1)
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    s = f * cum[-1]
    k = min(int(np.searchsorted(cum, s, side="right")) - 1, len(lengths) - 1)
    return path[k] + (s - cum[k]) / max(lengths[k], 1e-12) * (path[k + 1] - path[k])


def _sticker_quads(cell: Cell, world: CubeWorld, T_body: np.ndarray, T_layer=None, face=None):
    """Quads and colours of the 54 stickers; those of `face`'s layer posed by T_layer."""
    third = cell.cube_size / 3
    letters = world.cube.coloured_facelets
    n_face = None if face is None else NORMALS_GRID[face]
    quads, colours = [], []
    for p, n, letter in zip(_POSITIONS, _STICKER_NORMALS, letters):
        u = np.array([1, 0, 0]) if abs(n[0]) == 0 else np.array([0, 1, 0])
        v = np.cross(n, u)
        c = p * third + n * third * 0.5
        corners = [c + 0.45 * third * (su * u + sv * v) for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        T = T_layer if n_face is not None and p @ n_face == 1 else T_body
        quads.append([T[:3, :3] @ x + T[:3, 3] for x in corners])
        colours.append(STICKER.get(letter, "#999"))
    return quads, colours


def frame_pose(cell: Cell, arm: int, q, q0, T_cube0) -> np.ndarray:
    """Pose of something held by `arm` (posed T_cube0 when the arm was at q0) with the arm at q."""
    from manipla.robots.transforms import inverse

    a = cell.arms[arm]
    return (
        a.base
        @ _KINEMATICS.of(a.robot).tool_pose(q)
        @ inverse(a.base @ _KINEMATICS.of(a.robot).tool_pose(q0))
        @ T_cube0
    )


@dataclass(frozen=True)
class Moment:
    """The cell at one time of a plan: the step under way (`fraction` of it done), both arms'
    joints, the symbolic world before the step, and the poses of the cube's body and, while a
    layer turns, of that layer (`face`, in the cube frame), each carried by the gripper that
    holds it."""

    step: SkillStep
    fraction: float
    q: list
    before: CubeWorld
    after: CubeWorld
    T_body: np.ndarray
    T_layer: np.ndarray | None
    face: str | None


def moment_at(timeline, cell: Cell, t: float) -> Moment:
    """The cell at time t of a plan; `timeline` is what `steps_with_states` returns."""
    from manipla.robots.transforms import pose

    step, q0, before, after = next((x for x in reversed(timeline) if x[0].start <= t), timeline[0])
    f = min(1.0, max(0.0, (t - step.start) / step.duration)) if step.duration > 0 else 1.0
    q = list(q0)
    if step.path is not None:
        q[step.arm] = along(np.asarray(step.path), f)
    place = cell.handling_point if before.place == "hands" else cell.stand
    T0 = pose(place, ROTATIONS[before.orientation])
    T_body, T_layer, face = T0, None, None
    if step.skill == "Transfer":
        T_body = frame_pose(cell, step.arm, q[step.arm], q0[step.arm], T0)
    elif step.skill == "Turn":
        face = step.params.face
        layer_arm = next(k for k in (0, 1) if before.holds[k] and before.holds[k].face == face)
        T_body = frame_pose(cell, 1 - layer_arm, q[1 - layer_arm], q0[1 - layer_arm], T0)
        T_layer = frame_pose(cell, layer_arm, q[layer_arm], q0[layer_arm], T0)
    return Moment(step, f, q, before, after, T_body, T_layer, face)


GIF_SECONDS = 30.0  # how long the animation of a whole plan lasts at the default speed-up
GIF_FPS = 10  # frames per second of the animation: 100 ms each, a whole number of the GIF's 10 ms ticks


def default_speed(duration: float) -> float:
    """The speed-up that shows `duration` seconds of plan in about GIF_SECONDS (never slow motion)."""
    return max(1.0, round(duration / GIF_SECONDS, 1))


def draw_animation(
    data: dict,
    cell: Cell,
    path: str,
    start: float = 0.0,
    end: float | None = None,
    speed: float = 1.0,
    fps: int = GIF_FPS,
) -> int:
    """An animated GIF of the plan from `start` to `end` (default: its end), `speed` times
    faster than the plan runs: arms, and the cube with its layers turning (each part carried by
    the gripper that holds it). The last frame is the plan at `end`. Returns the number of
    frames; each lasts 1/fps s."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    from PIL import Image

    from .labels import step_labels

    timeline = steps_with_states(data, cell)
    plan_end = max(s.end for s, *_ in timeline)
    end = plan_end if end is None else min(end, plan_end)
    moving = [label for step, label in zip(data["steps"], step_labels(data["steps"])) if step["skill"] != "Hold"]
    labels = {id(s): label for (s, *_), label in zip(timeline, moving)}  # the timeline leaves out the Holds
    count = int(np.ceil((end - start) * fps / speed - 1e-9)) + 1
    frames = []
    for t in np.minimum(start + np.arange(count) * speed / fps, end):
        m = moment_at(timeline, cell, t)
        step, q, before = m.step, m.q, m.before
        T_body, T_layer, face = m.T_body, m.T_layer, m.face
        fig = plt.figure(figsize=(4.6, 4.2))
        ax = fig.add_subplot(projection="3d", computed_zorder=False)  # drawn in order: table, arms, cube
        _draw_table(ax, cell)
        for k in (0, 1):
            _draw_arm(ax, cell, k, q[k], scale=500)
        quads, colours = _sticker_quads(cell, before, T_body, T_layer, face)
        ax.add_collection3d(Poly3DCollection(quads, facecolors=colours, edgecolors="k", linewidths=0.3))
        _frame_view(ax, T_body[:3, 3], 0.16, elev=20)  # the view follows the cube: stand, hands, stand
        pace = "" if speed == 1 else f" ×{speed:g}"
        what = labels[id(step)].full
        ax.set_title(
            f"{t:5.1f} s{pace}  {step.skill} {'' if what == step.skill else what}".rstrip(),
            fontsize=9,
            family="monospace",
        )
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=84)
        plt.close(fig)
        frames.append(Image.open(buffer).convert("P", palette=Image.Palette.ADAPTIVE))
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0)
    return len(frames)
