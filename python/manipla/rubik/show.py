"""Pictures and timelines of Rubik plans.

``timeline_text``: one line per skill step (time, arm, skill, what it does
— labels.py —, duration, note). ``timeline_svg``: a Gantt chart with one
lane per arm and Localize across both, each step a bar coloured by skill,
split where it crosses a row's end, labelled where its label fits.
``grasps_svg``: the 48 grasp configurations, face by face — each face seen
from outside, with the jaw pads (the filled one marks roll 0°'s first
finger) and the layers held.
"""

from __future__ import annotations

from xml.sax.saxutils import escape

import numpy as np

from .grasps import Grasp
from .labels import step_labels
from .orientation import FACES, _POSITIONS

COLOURS = {
    "Localize": "#9e9e9e",
    "Reach": "#64b5f6",
    "Grasp": "#1565c0",
    "Transfer": "#ffb74d",
    "Turn": "#e53935",
    "Hold": "#f8bbd0",
    "Release": "#81c784",
}


DARK = {"Localize", "Grasp", "Turn"}  # bars labelled in white
FONT_PX = 10  # the timeline's label font size
CHAR_PX = 6.5  # a generous width of one character at FONT_PX (sans-serif, digits and capitals)
ROW_S = 60.0  # seconds per timeline row


def text_px(text: str, font_px: float = FONT_PX) -> float:
    """Estimated width of `text` in pixels: what the timeline uses to decide whether a label fits."""
    return len(text) * CHAR_PX * font_px / FONT_PX


def timeline_text(data: dict, arms: list[str], limit: int | None = None) -> str:
    labels = step_labels(data["steps"])
    rows = [f"{'start s':>8} {'arm':<6} {'skill':<9} {'what':<16} {'dur s':>6}  note"]
    for step, label in list(zip(data["steps"], labels))[:limit]:
        arm = "-" if step["arm"] is None else arms[step["arm"]]
        rows.append(
            f"{step['start']:8.2f} {arm:<6} {step['skill']:<9} {label.full:<16} "
            f"{step['duration']:6.2f}  {step.get('note', '')}"
        )
    if limit is not None and len(data["steps"]) > limit:
        rows.append(f"… {len(data['steps']) - limit} more steps")
    return "\n".join(rows)


def _pieces(start: float, duration: float) -> list[tuple[int, float, float]]:
    """(row, from, to) in seconds within the row: a step split where it crosses a row's end."""
    out, t, end = [], start, start + duration
    while True:
        row = int(t // ROW_S)
        stop = min(end, (row + 1) * ROW_S)
        out.append((row, t - row * ROW_S, stop - row * ROW_S))
        if stop >= end - 1e-6:  # no sliver of a bar for a step that ends on a row's end
            return out
        t = stop


def _fitting(label, width: float) -> str:
    """The longest of the label's forms that fits a bar `width` px wide with 2 px each side, else ''."""
    return next((t for t in (label.full, label.short, label.tiny) if t and text_px(t) + 4 <= width), "")


def timeline_svg(data: dict, arms: list[str], width: int = 1600) -> str:
    """Gantt chart of the plan: one lane per arm, Localize (no arm) across both, rows of 60 s;
    a step that crosses a row's end is drawn in both rows. Each step is a ``<g data-step="i">``
    of its bars and, in its widest bar, the longest form of its label that fits (none when none
    does; the bar's tooltip has the full label)."""
    lane, gap, left = 26, 18, 76
    total = max((s["start"] + s["duration"] for s in data["steps"]), default=0.0)
    rows = max(1, int(np.ceil(total / ROW_S - 1e-9)))
    scale = (width - left - 10) / ROW_S
    height = rows * (2 * lane + gap) + 60
    chosen = data["estimates"].get("chosen") or {}
    title = f"{data.get('cell', '')}: {chosen.get('moves', '')} — {total:.1f} s"
    if text_px(title, 13) > width - 20:
        title = f"{data.get('cell', '')}: {chosen.get('length', '')} moves — {total:.1f} s"
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" '
        f'font-size="{FONT_PX}">',
        '<rect width="100%" height="100%" fill="white"/>',
        f'<text x="10" y="16" font-size="13">{escape(title)}</text>',
    ]
    for i, (step, label) in enumerate(zip(data["steps"], step_labels(data["steps"]))):
        out.append(_step_svg(i, step, label, lane, gap, left, scale))
    for row in range(rows):
        y = 30 + row * (2 * lane + gap)
        for k, name in enumerate(arms):
            out.append(f'<text x="4" y="{y + k * lane + 15}">{escape(f"{name} {row * ROW_S:.0f}s"[:11])}</text>')
    x = left
    for skill, colour in COLOURS.items():
        out.append(
            f'<rect x="{x}" y="{height - 20}" width="12" height="12" fill="{colour}"/>'
            f'<text x="{x + 16}" y="{height - 10}">{skill}</text>'
        )
        x += 90
    out.append("</svg>")
    return "\n".join(out)


def _step_svg(i: int, step: dict, label, lane: int, gap: int, left: int, scale: float) -> str:
    colour = COLOURS.get(step["skill"], "#cccccc")
    tip = escape(f"{step['skill']} {label.full} {step['start']:.2f}–{step['start'] + step['duration']:.2f} s")
    parts, widest = [f'<g data-step="{i}" data-skill="{step["skill"]}">'], None
    for row, t0, t1 in _pieces(step["start"], step["duration"]):
        y = 30 + row * (2 * lane + gap) + (0 if step["arm"] is None else step["arm"] * lane)
        h = (2 * lane if step["arm"] is None else lane) - 4
        x, w = left + t0 * scale, max((t1 - t0) * scale, 1.0)
        parts.append(
            f'<rect x="{x:.1f}" y="{y}" width="{w:.1f}" height="{h}" fill="{colour}"><title>{tip}</title></rect>'
        )
        if widest is None or w > widest[2]:
            widest = (x, y, w, h)
    assert widest is not None  # _pieces gives every step at least one piece
    text = _fitting(label, widest[2])
    if text:
        x, y, w, h = widest
        ink = "white" if step["skill"] in DARK else "black"
        parts.append(
            f'<text x="{x + 2:.1f}" y="{y + h / 2 + 3.5:.1f}" fill="{ink}" data-box-width="{w:.1f}">'
            f"{escape(text)}</text>"
        )
    parts.append("</g>")
    return "".join(parts)


def _face_axes(face: str) -> tuple[np.ndarray, np.ndarray]:
    """Cube-frame directions of a face's columns (right) and rows (down) as seen from outside."""
    k = FACES.index(face) * 9
    return _POSITIONS[k + 1] - _POSITIONS[k], _POSITIONS[k + 3] - _POSITIONS[k]


def grasps_svg(cell_size: int = 56) -> str:
    """6 rows (faces) × 8 columns (rolls 0–270° × one or two layers)."""
    pad, left, top = 18, 40, 40
    w = left + 8 * (cell_size + pad) + 10
    h = top + 6 * (cell_size + pad) + 10
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="11">',
        '<rect width="100%" height="100%" fill="white"/>',
        '<text x="10" y="16" font-size="13">Grasp configurations: each face seen from outside; jaw pads '
        "(filled = first finger); bar = layers held (F_f1: one, F_f2: two)</text>",
    ]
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
    u, v = float(jaw @ right), float(jaw @ down)  # jaw direction on the drawn face
    c = size / 2
    parts = [f'<rect x="{x0}" y="{y0}" width="{size}" height="{size}" fill="#fafafa" stroke="#333"/>']
    for k in (1, 2):
        parts.append(
            f'<line x1="{x0 + k * size / 3}" y1="{y0}" x2="{x0 + k * size / 3}" y2="{y0 + size}" '
            f'stroke="#ccc"/><line x1="{x0}" y1="{y0 + k * size / 3}" x2="{x0 + size}" '
            f'y2="{y0 + k * size / 3}" stroke="#ccc"/>'
        )
    for sign, fill in ((1, "#1565c0"), (-1, "white")):
        px, py = x0 + c + sign * u * (c + 3), y0 + c + sign * v * (c + 3)
        wx, wy = (6, size / 3) if abs(u) > 0.5 else (size / 3, 6)
        parts.append(
            f'<rect x="{px - wx / 2:.1f}" y="{py - wy / 2:.1f}" width="{wx:.1f}" height="{wy:.1f}" '
            f'fill="{fill}" stroke="#1565c0"/>'
        )
    for layer in range(3):
        fill = "#e53935" if layer < g.depth else "#eee"
        parts.append(
            f'<rect x="{x0 + size + 3}" y="{y0 + layer * size / 3 + 1:.1f}" width="5" '
            f'height="{size / 3 - 2:.1f}" fill="{fill}"/>'
        )
    return "".join(parts)
