"""One picture of a closed-chain plan: joints, object vs desired, residuals."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .initial import min_clearance  # noqa: E402
from .planner import ClosedChainProblem, ClosedChainResult  # noqa: E402


def plot_plan(problem: ClosedChainProblem, result: ClosedChainResult, out: str | Path, title: str = "") -> Path:
    """Write a 2×3 figure (PNG or SVG by the file's suffix)."""
    if result.path is None:
        raise ValueError(f"no path to draw: {result.status}")
    m, s, Q, path = problem.mechanism, result.s, result.Q, result.path
    fig, ax = plt.subplots(2, 3, figsize=(17, 8), constrained_layout=True)
    for k, sl in enumerate(m.arm_slices):
        for j in range(sl.start, sl.stop):
            ax[0, 0].plot(
                s,
                Q[:, j],
                ("-" if k == 0 else "--"),
                lw=1.2,
                label=f"arm {k + 1} · {m.arms[k].robot.joint_names[j - sl.start]}",
            )
    ax[0, 0].set(title="joint paths q(s)", xlabel="s", ylabel="rad")
    ax[0, 0].legend(fontsize=6, ncol=2)

    actual = np.array([m.object_pose(q)[:3, 3] for q in Q])
    wanted = np.array([problem.desired_pose(si)[:3, 3] for si in s])
    for i, name in enumerate("xyz"):
        (line,) = ax[0, 1].plot(s, actual[:, i], lw=1.6, label=f"{name} planned")
        ax[0, 1].plot(s, wanted[:, i], ":", color=line.get_color(), lw=1.2, label=f"{name} desired")
    ax[0, 1].set(title="object position: planned vs desired", xlabel="s", ylabel="m")
    ax[0, 1].legend(fontsize=7, ncol=3)

    raw = path.spline(s)
    spline_res = np.linalg.norm(np.asarray(m.closure_fn.map(s.size)(raw.T)), axis=0)
    exec_res = np.linalg.norm(np.asarray(m.closure_fn.map(s.size)(Q.T)), axis=0)
    ax[1, 0].semilogy(s, np.maximum(spline_res, 1e-17), label="spline before projection")
    ax[1, 0].semilogy(s, np.maximum(exec_res, 1e-17), label="executed (projected)")
    for knot in path.spline.knots:
        ax[1, 0].axvline(knot, color="0.85", lw=0.5, zorder=0)
    ax[1, 0].set(title="closure residual ‖h(q(s))‖", xlabel="s")
    ax[1, 0].legend(fontsize=8)

    if m.obstacles:
        ax[1, 1].plot(s, min_clearance(m, Q), lw=1.4)
        ax[1, 1].axhline(0.0, color="red", lw=0.8)
    ax[1, 1].set(title="smallest clearance (m)", xlabel="s", ylabel="m")
    _views(problem, Q, actual, wanted, ax[0, 2], ax[1, 2])
    fig.suptitle(title or f"closed-chain plan: {result.status}")
    out = Path(out)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _views(problem, Q, actual, wanted, side, top):
    """Side (y–z) and top (x–y) views: obstacles, object path, arm snapshots."""
    from matplotlib.patches import Rectangle

    from .mechanism import Box

    m = problem.mechanism
    for axis, (i, j), name in ((side, (1, 2), "side view (y–z)"), (top, (0, 1), "top view (x–y)")):
        for ob in m.obstacles:
            if isinstance(ob, Box):
                lo = ob.centre - ob.half_extents
                axis.add_patch(
                    Rectangle((lo[i], lo[j]), 2 * ob.half_extents[i], 2 * ob.half_extents[j], color="0.75", zorder=0)
                )
        for k in np.linspace(0, len(Q) - 1, 6).astype(int):
            centres = np.asarray(m.sphere_centres_fn(Q[k])).T
            axis.scatter(centres[:, i], centres[:, j], s=4, color="tab:blue", alpha=0.35, lw=0)
        axis.plot(wanted[:, i], wanted[:, j], ":", color="k", label="desired object path")
        axis.plot(actual[:, i], actual[:, j], color="tab:red", lw=2, label="planned object path")
        axis.set(title=name + ": spheres at 6 instants", xlabel="xyz"[i] + " (m)", ylabel="xyz"[j] + " (m)")
        axis.set_aspect("equal", adjustable="datalim")
        axis.legend(fontsize=7)
