"""Pictures of the cell and of the grasp enumeration (matplotlib, PNG or SVG).

``draw_moments``: the two arms, the table and the cube with its stickers at
chosen moments of a plan (each moment = the start of one skill step), the
arms' joints and the cube's state replayed from the plan file itself.
``draw_grasps``: the 8 grasp configurations of every face, as the SVG of
show.py but rendered by matplotlib, for the docs.
"""

from __future__ import annotations

import numpy as np

from manipla.cube import Cube
from manipla.skills import replay

from .cell import Cell
from .collision import arm_capsules
from .domain import SKILLS, CubeWorld
from .orientation import _POSITIONS, _STICKER_NORMALS, ROTATIONS
from .planfile import skills_from_dict

STICKER = {"U": "#f5f5f5", "R": "#c62828", "F": "#2e7d32", "D": "#fdd835", "L": "#ef6c00", "B": "#1565c0"}
ARM_COLOURS = ("#455a64", "#6d4c41")


def _state_at(data: dict, cell: Cell, index: int):
    """(joints of both arms, symbolic world) just before step `index`."""
    steps = skills_from_dict(data).steps
    q = [a.home.copy() for a in cell.arms]
    for s in steps[:index]:
        if s.path is not None:
            q[s.arm] = np.asarray(s.path[-1])
    world = replay(steps[:index], SKILLS, CubeWorld(Cube.from_facelets(data["facelets"]).facelets,
                                                   cube_size=cell.cube_size, jaw_width=cell.gripper.jaw_width))
    return q, world


def _draw_cube(ax, cell: Cell, world: CubeWorld):
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    R = ROTATIONS[world.orientation]
    centre = cell.handling_point if world.place == "hands" else cell.stand
    third = cell.cube_size / 3
    letters = world.cube.coloured_facelets
    polys, colours = [], []
    for p, n, letter in zip(_POSITIONS, _STICKER_NORMALS, letters):
        u = np.array([1, 0, 0]) if abs(n[0]) == 0 else np.array([0, 1, 0])
        v = np.cross(n, u)
        c = p * third + n * third * 0.5           # face-centre of this sticker (cube frame)
        corners = [c + 0.45 * third * (su * u + sv * v) for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        polys.append([centre + R @ x for x in corners])
        colours.append(STICKER.get(letter, "#999"))
    ax.add_collection3d(Poly3DCollection(polys, facecolors=colours, edgecolors="k", linewidths=0.3))


def _draw_arm(ax, cell: Cell, k: int, q, scale: float = 90):
    caps = arm_capsules(cell, cell.arms[k], q)
    for a, b, r in zip(caps.a, caps.b, caps.radius):
        ax.plot(*zip(a, b), color=ARM_COLOURS[k], linewidth=max(1.0, r * scale), solid_capstyle="round")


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
            c = cell.handling_point if world.place == "hands" else cell.stand
            ax.set_xlim(c[0] - span, c[0] + span)
            ax.set_ylim(c[1] - span, c[1] + span)
            ax.set_zlim(c[2] - span, c[2] + span)
            ax.set_box_aspect((1, 1, 1))
            ax.view_init(elev=22, azim=-60)
            ax.set_axis_off()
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
    fig.suptitle("Grasp configurations: 8 per face (roll × layers held); face seen from outside, "
                 "jaw pads (filled = first finger), layers held (red)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
