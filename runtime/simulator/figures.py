"""Figures of a run (matplotlib, imported only inside the functions that draw): trajectories on the
map (`draw`, `plot`), an animation (`animate`), and deterministic saving (`save`)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from .. import geometry
from ..controller import ControllerError
from .world import Result

FIGURES = {"plot": (".png", ".svg"), "animate": (".gif", ".mp4")}   # the figure options and their file types


def _draw_map(ax, ws) -> None:
    from matplotlib.patches import Polygon as Patch

    for r in ws.regions:
        ring = geometry.vertices(geometry.bounding_box(r.shape)) if ws.dimension == 3 else None
        if ring is None:
            pts = geometry.triangulate(r.shape) if not geometry.is_convex(r.shape) else [geometry.vertices(r.shape)]
            for tri in pts:
                ax.add_patch(Patch(np.asarray(tri), closed=True, facecolor="#f2f2f2", edgecolor="none"))
            outline = np.asarray(geometry.vertices(r.shape))
            ax.add_patch(Patch(outline, closed=True, fill=False, edgecolor="#999999", linewidth=0.8))
            c = np.mean(outline, axis=0)
            ax.text(c[0], c[1], r.name, ha="center", va="center", fontsize=7, color="#666666")
    for o in ws.obstacles:
        for part in geometry.convex_parts(o.shape):
            if ws.dimension == 2:
                from scipy.spatial import ConvexHull

                hull = np.asarray(part)[ConvexHull(part).vertices]
                ax.add_patch(Patch(hull, closed=True, facecolor="#555555", edgecolor="none"))


COLOURS = ("tab:blue", "tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:cyan")


def draw(ax, result: Result, title: str | None = None) -> None:
    """Trajectories of one run on a matplotlib axis (2D, or a 3D axis for 3D maps): robots in colour
    from their start dot, obstacles dashed orange, deadlock events as crosses (green resolved, red not)."""
    ws = result.package.workspace
    box = geometry.bounding_box(ws.boundary)
    three = ws.dimension == 3
    if not three:
        _draw_map(ax, ws)
    dt = float(result.times[1] - result.times[0]) if len(result.times) > 1 else 1.0
    for i, (n, P) in enumerate(result.robots.items()):
        if len(P):
            c = COLOURS[i % len(COLOURS)]
            ax.plot(*P.T, color=c, linewidth=1.2, label=n)
            ax.plot(*P[0], "o", color=c, markersize=4)
    for j, P in enumerate(result.obstacles):
        if len(P):
            ax.plot(*P.T, color="tab:orange", linewidth=0.8, linestyle="--",
                    label="dynamic obstacle" if j == 0 else None)
    for e in result.events:
        P = result.robots[e["robots"][0]]
        k = min(len(P) - 1, int(round(e["time"] / dt)))
        ax.plot(*P[k], "x", color="green" if e["resolved"] else "red", markersize=7)
    ax.set_xlim(box.lo[0], box.hi[0])
    ax.set_ylim(box.lo[1], box.hi[1])
    if three:
        ax.set_zlim(box.lo[2], box.hi[2])
    else:
        ax.set_aspect("equal")
    m = result.metrics
    if title is None:
        title = (f"{result.package.manifest['mission']}: seed {m['seed']}, {m['obstacles']} {m['obstacle_kind']} "
                 f"obstacle(s), {m['collisions']} collisions, {m['deadlocks_resolved']}/{m['deadlocks']} "
                 "deadlocks resolved")
    ax.set_title(title, fontsize=8)
    ax.legend(fontsize=7, loc="upper right")


def save(fig, path: str | Path) -> Path:
    """Save a figure as png or svg (svg without date and with a fixed hash salt: deterministic)."""
    import matplotlib

    path = Path(path)
    if path.suffix == ".svg":
        matplotlib.rcParams["svg.hashsalt"] = "rmc"
        fig.savefig(path, metadata={"Date": None})
    else:
        fig.savefig(path, dpi=120)
    return path


def plot(result: Result, path: str | Path) -> Path:
    """`draw` one run to a png or svg file."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(7, 5))
    ax = fig.add_subplot(111, projection="3d" if result.package.workspace.dimension == 3 else None)
    draw(ax, result)
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)
    return Path(path)


def animate(result: Result, path: str | Path, *, fps: int = 10, speedup: float = 4.0) -> Path:
    """An animation of the run (gif with pillow; mp4 needs ffmpeg on the PATH)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter

    path = Path(path)
    if path.suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ControllerError("writing .mp4 needs ffmpeg on the PATH; write a .gif instead")
    if path.suffix not in (".gif", ".mp4"):
        raise ControllerError(f"cannot animate to `{path}`: write .gif or .mp4")
    ws = result.package.workspace
    dt = float(result.times[1] - result.times[0]) if len(result.times) > 1 else 0.1
    stride = max(1, int(round(speedup / (fps * dt))))
    frames = range(0, len(result.times), stride)
    fig = plt.figure(figsize=(6, 4.5))
    three = ws.dimension == 3
    ax = fig.add_subplot(111, projection="3d") if three else fig.add_subplot(111)
    box = geometry.bounding_box(ws.boundary)

    def draw(k: int):
        ax.clear()
        if not three:
            _draw_map(ax, ws)
            ax.set_aspect("equal")
        ax.set_xlim(box.lo[0], box.hi[0])
        ax.set_ylim(box.lo[1], box.hi[1])
        if three:
            ax.set_zlim(box.lo[2], box.hi[2])
        for i, (n, P) in enumerate(result.robots.items()):
            c = COLOURS[i % len(COLOURS)]
            ax.plot(*P[:k + 1].T, color=c, linewidth=0.8)
            ax.scatter(*P[k], color=c, s=30)
        for P in result.obstacles:
            ax.scatter(*P[k], color="tab:orange", s=30)
        ax.set_title(f"t = {result.times[k]:.1f} s", fontsize=8)

    anim = FuncAnimation(fig, draw, frames=frames)
    writer = PillowWriter(fps=fps) if path.suffix == ".gif" else FFMpegWriter(fps=fps)
    anim.save(str(path), writer=writer)
    plt.close(fig)
    return path
