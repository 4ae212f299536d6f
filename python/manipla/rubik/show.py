"""Pictures and timelines of Rubik plans.

``timeline_text``: one line per skill step (time, arm, skill, face, angle,
grasp, duration). ``timeline_svg``: a Gantt chart with one lane per arm,
each step a bar coloured by skill and labelled with its face or grasp.
``grasps_svg``: the 48 grasp configurations, face by face — each face seen
from outside, with the jaw pads (the filled one marks roll 0°'s first
finger) and the layers held.
"""

from __future__ import annotations

from xml.sax.saxutils import escape

import numpy as np

from .grasps import Grasp
from .orientation import FACES, _POSITIONS

COLOURS = {"Localize": "#9e9e9e", "Reach": "#64b5f6", "Grasp": "#1565c0", "Transfer": "#ffb74d",
           "Turn": "#e53935", "Hold": "#f8bbd0", "Release": "#81c784"}


def _describe(step: dict) -> str:
    p = step["params"]
    if step["skill"] == "Turn":
        return f"{p['move']} ({p['quarters'] * 90:+d}°)"
    if step["skill"] in ("Reach", "Grasp") and p.get("grasp"):
        g = Grasp(**p["grasp"])
        return g.name
    if step["skill"] == "Reach":
        return "home"
    if step["skill"] == "Transfer":
        return f"to {p['place']}"
    return ""


def timeline_text(data: dict, arms: list[str], limit: int | None = None) -> str:
    rows = [f"{'start s':>8} {'arm':<6} {'skill':<9} {'what':<14} {'dur s':>6}  note"]
    for step in data["steps"][:limit]:
        arm = "-" if step["arm"] is None else arms[step["arm"]]
        rows.append(f"{step['start']:8.2f} {arm:<6} {step['skill']:<9} {_describe(step):<14} "
                    f"{step['duration']:6.2f}  {step.get('note', '')}")
    if limit is not None and len(data["steps"]) > limit:
        rows.append(f"… {len(data['steps']) - limit} more steps")
    return "\n".join(rows)


def timeline_svg(data: dict, arms: list[str], width: int = 1600) -> str:
    """Gantt chart of the plan; wraps into rows of 60 s."""
    span, lane, gap, left = 60.0, 26, 18, 70
    total = max((s["start"] + s["duration"] for s in data["steps"]), default=0.0)
    rows = int(np.ceil(total / span)) or 1
    scale = (width - left - 10) / span
    height = rows * (2 * lane + gap) + 60
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" '
           f'font-size="10">', '<rect width="100%" height="100%" fill="white"/>',
           f'<text x="10" y="16" font-size="13">{escape(data.get("cell", ""))}: '
           f'{escape(data["estimates"]["chosen"]["moves"] if data["estimates"].get("chosen") else "")} — '
           f'{total:.1f} s</text>']
    for step in data["steps"]:
        if step["arm"] is None:
            continue
        row, t0 = divmod(step["start"], span)
        y = 30 + int(row) * (2 * lane + gap) + step["arm"] * lane
        w = max(step["duration"] * scale, 1.0)
        x = left + t0 * scale
        colour = COLOURS.get(step["skill"], "#cccccc")
        out.append(f'<rect x="{x:.1f}" y="{y}" width="{w:.1f}" height="{lane - 4}" fill="{colour}">'
                   f'<title>{escape(step["skill"])} {escape(_describe(step))} {step["duration"]:.2f} s</title></rect>')
        if w > 28:
            out.append(f'<text x="{x + 2:.1f}" y="{y + 15}">{escape(_describe(step)[:int(w / 6)])}</text>')
    for row in range(rows):
        y = 30 + row * (2 * lane + gap)
        for k, name in enumerate(arms):
            out.append(f'<text x="4" y="{y + k * lane + 15}">{escape(name)} {row * 60}s</text>')
    x = left
    for skill, colour in COLOURS.items():
        out.append(f'<rect x="{x}" y="{height - 20}" width="12" height="12" fill="{colour}"/>'
                   f'<text x="{x + 16}" y="{height - 10}">{skill}</text>')
        x += 90
    out.append("</svg>")
    return "\n".join(out)


def _face_axes(face: str) -> tuple[np.ndarray, np.ndarray]:
    """Cube-frame directions of a face's columns (right) and rows (down) as seen from outside."""
    k = FACES.index(face) * 9
    return _POSITIONS[k + 1] - _POSITIONS[k], _POSITIONS[k + 3] - _POSITIONS[k]


def grasps_svg(cell_size: int = 56) -> str:
    """6 rows (faces) × 8 columns (rolls 0–270° × one or two layers)."""
    pad, left, top = 18, 40, 40
    w = left + 8 * (cell_size + pad) + 10
    h = top + 6 * (cell_size + pad) + 10
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="11">',
           '<rect width="100%" height="100%" fill="white"/>',
           '<text x="10" y="16" font-size="13">Grasp configurations: each face seen from outside; jaw pads '
           '(filled = first finger); bar = layers held (F_f1: one, F_f2: two)</text>']
    for col in range(8):
        roll, depth = col // 2, 1 + col % 2
        out.append(f'<text x="{left + col * (cell_size + pad) + 4}" y="{top - 8}">{roll * 90}°/{depth}</text>')
    for row, face in enumerate(FACES):
        right, down = _face_axes(face)
        y0 = top + row * (cell_size + pad)
        out.append(f'<text x="10" y="{y0 + cell_size / 2 + 4}" font-size="14">{face}</text>')
        for col in range(8):
            g = Grasp(face, col // 2, 1 + col % 2)
            x0 = left + col * (cell_size + pad)
            out.append(_grasp_icon(g, x0, y0, cell_size, right, down))
    out.append("</svg>")
    return "\n".join(out)


def _grasp_icon(g: Grasp, x0, y0, size, right, down) -> str:
    jaw = g.jaw_axis()
    u, v = float(jaw @ right), float(jaw @ down)       # jaw direction on the drawn face
    c = size / 2
    parts = [f'<rect x="{x0}" y="{y0}" width="{size}" height="{size}" fill="#fafafa" stroke="#333"/>']
    for k in (1, 2):
        parts.append(f'<line x1="{x0 + k * size / 3}" y1="{y0}" x2="{x0 + k * size / 3}" y2="{y0 + size}" '
                     f'stroke="#ccc"/><line x1="{x0}" y1="{y0 + k * size / 3}" x2="{x0 + size}" '
                     f'y2="{y0 + k * size / 3}" stroke="#ccc"/>')
    for sign, fill in ((1, "#1565c0"), (-1, "white")):
        px, py = x0 + c + sign * u * (c + 3), y0 + c + sign * v * (c + 3)
        wx, wy = (6, size / 3) if abs(u) > 0.5 else (size / 3, 6)
        parts.append(f'<rect x="{px - wx / 2:.1f}" y="{py - wy / 2:.1f}" width="{wx:.1f}" height="{wy:.1f}" '
                     f'fill="{fill}" stroke="#1565c0"/>')
    for layer in range(3):
        fill = "#e53935" if layer < g.depth else "#eee"
        parts.append(f'<rect x="{x0 + size + 3}" y="{y0 + layer * size / 3 + 1:.1f}" width="5" '
                     f'height="{size / 3 - 2:.1f}" fill="{fill}"/>')
    return "".join(parts)
