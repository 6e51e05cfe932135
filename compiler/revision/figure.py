"""The map with the revisions on it, as Fig. 3a of the paper: one marker per (robot, region, target)
transition, green where deadlock is allowed, yellow where it is allowed in part (not repeatedly, or not
while another robot is in some regions), red where it is not allowed. The marker of α → β sits inside α on the way to β (waiting in α: at α's centre), with
the robot's number beside it. matplotlib is imported here only (Agg backend, no display needed); 3D
maps are drawn as their regions' bounding boxes in a 3D view.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...runtime import geometry
from .explain import GREEN, RED, YELLOW, transition_colours

FORMATS = (".png", ".svg")
COLOUR_VALUES = {GREEN: "#2ca02c", YELLOW: "#e6b400", RED: "#d62728"}
LEGEND = {GREEN: "deadlock allowed", YELLOW: "allowed in part", RED: "not allowed"}


def _toward(shape, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """A point inside `shape` on the segment start → goal, 60 % of the way to where it leaves."""
    lo, hi = 0.0, 1.0
    if geometry.contains_point(shape, goal):
        lo = 1.0
    else:
        for _ in range(30):
            mid = (lo + hi) / 2
            if geometry.contains_point(shape, start + mid * (goal - start)):
                lo = mid
            else:
                hi = mid
    return start + 0.6 * lo * (goal - start)


def marker_positions(workspace, spec) -> dict[tuple[str, str, str], np.ndarray]:
    """Where each (robot, region, target) marker goes; robots are spread a little apart."""
    m = spec.motion
    shapes = {r.name: r.shape for r in workspace.regions}
    centres = {name: np.asarray(geometry.centroid(shape), dtype=float) for name, shape in shapes.items()}
    spread = 0.04 * _size(workspace)
    out = {}
    for i, robot in enumerate(m.robots):
        offset = (i - (len(m.robots) - 1) / 2) * spread
        for alpha in m.regions:
            for beta in m.slots(alpha):
                c = centres[alpha]
                if beta == alpha:
                    p = c.copy()
                    p[0] += offset
                else:
                    p = _toward(shapes[alpha], c, centres[beta])
                    d = centres[beta] - c
                    normal = np.zeros_like(d)
                    normal[0], normal[1] = -d[1], d[0]
                    norm = np.linalg.norm(normal)
                    if norm > 0:
                        p = p + offset * normal / norm
                out[(robot.name, alpha, beta)] = p
    return out


def draw_revisions(workspace, revision, spec, path: str | Path) -> None:
    """Write the figure to `path` (.png or .svg)."""
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams["svg.hashsalt"] = "rmc"   # stable element ids: the same figure, the same file
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    path = Path(path)
    colours = transition_colours(revision, spec)
    positions = marker_positions(workspace, spec)
    robots = [r.name for r in spec.motion.robots]
    three_d = workspace.dimension == 3
    fig = plt.figure(figsize=(8, 6), dpi=120)
    ax = fig.add_subplot(projection="3d" if three_d else None)
    for region in workspace.regions:
        _draw_shape(ax, region.shape, three_d, fill="#f2f2f2", edge="#555555")
        c = np.asarray(geometry.centroid(region.shape), dtype=float)
        label_at = c + (np.array([0, 0.18, 0][:len(c)]) * geometry.extent(region.shape))
        ax.text(*label_at, region.name.replace("_", " "), ha="center", va="center", fontsize=9, color="#333333")
    for obstacle in workspace.obstacles:
        _draw_shape(ax, obstacle.shape, three_d, fill="#9e9e9e", edge="#616161")
    for (robot, alpha, beta), p in sorted(positions.items()):
        colour = COLOUR_VALUES[colours[(robot, alpha, beta)]]
        ax.scatter(*p, s=60, color=colour, edgecolors="black", linewidths=0.5, zorder=3)
        ax.text(*(p + np.r_[0.014, 0.014, 0][:len(p)] * _size(workspace)), str(robots.index(robot) + 1),
                fontsize=7, zorder=4)
    handles = [Line2D([], [], marker="o", linestyle="", markerfacecolor=COLOUR_VALUES[c], markeredgecolor="black",
                      label=LEGEND[c]) for c in (GREEN, YELLOW, RED)]
    ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.9)
    names = ", ".join(f"{i + 1} = {r}" for i, r in enumerate(robots))
    ax.set_title(f"{spec.name}: deadlock assumptions per transition (robots {names})", fontsize=10)
    if not three_d:
        ax.set_aspect("equal")
        ax.autoscale()
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    fig.tight_layout()
    # fixed metadata so the same revision gives the same file
    metadata = {"Software": None} if path.suffix == ".png" else {"Date": None, "Creator": None}
    fig.savefig(path, metadata=metadata)
    plt.close(fig)


def _size(workspace) -> float:
    return geometry.extent(workspace.boundary) if workspace.boundary is not None else 1.0


def _draw_shape(ax, shape, three_d: bool, fill: str, edge: str) -> None:
    if not three_d:
        ring = geometry.vertices(shape)
        ax.fill(ring[:, 0], ring[:, 1], facecolor=fill, edgecolor=edge, linewidth=1.0, zorder=1)
        return
    box = geometry.bounding_box(shape)
    lo, hi = np.asarray(box.lo, dtype=float), np.asarray(box.hi, dtype=float)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    for i in range(8):
        for j in range(i + 1, 8):
            if np.count_nonzero(corners[i] != corners[j]) == 1:
                ax.plot(*zip(corners[i], corners[j]), color=edge, linewidth=0.8)
