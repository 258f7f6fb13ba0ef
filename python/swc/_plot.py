"""``Controller.plot``: the controller map of ``swc plot`` drawn with matplotlib.

What is drawn comes from the library (``swc::emit::plot::content``, the same panels, classes,
colours, goal, boxes and title ``swc plot`` renders); only the rendering is matplotlib's: the
cells as one image per panel (outlined where they are large, as ``swc plot`` does), the goal's outline dashed along the cells' sides, the spec's safe
boxes outlined in black, avoid boxes hatched in purple, the target in dark green, and a
trajectory as segments in the colour of the mode applied in each period over a faint white
halo, a ring at its start and an arrowhead at every tenth of the run.
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

MATPLOTLIB_MISSING = (
    "Controller.plot needs matplotlib, which is not installed: `pip install matplotlib` "
    "(or draw the CLI's picture without it: ctl.save(\"map.png\"))"
)


# `swc plot` outlines cells at least 6 pixels wide and high: at most 94 across its 564-pixel
# plotting area, 60 up its smallest height (360 pixels).
OUTLINE_MAX = (94, 60)
CELL_OUTLINE = (60, 60, 60)


def _pyplot():
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise ImportError(MATPLOTLIB_MISSING) from e
    return plt


def _rgb(c: Sequence[int]) -> Tuple[float, float, float]:
    return (c[0] / 255.0, c[1] / 255.0, c[2] / 255.0)


def _trajectory_of(trajectory: Any, pair: Tuple[int, int], modes: int):
    """(points (K, 2) on the picture's axes, mode per sample (K,)) of a Simulation or of an
    (x, mode) pair: x an (K, n) array of states, mode K mode indices."""
    if hasattr(trajectory, "x") and hasattr(trajectory, "mode"):
        x, mode = trajectory.x, trajectory.mode
    else:
        try:
            x, mode = trajectory
        except (TypeError, ValueError):
            raise TypeError(
                "trajectory is a swc.Simulation or a pair (x, mode): x an (K, n) array of states, "
                "mode K mode indices"
            ) from None
    x = np.asarray(x, dtype=np.float64)
    mode = np.asarray(mode, dtype=np.int64).reshape(-1)
    if x.ndim != 2 or x.shape[0] != mode.shape[0] or x.shape[1] <= max(pair):
        raise ValueError(
            f"the trajectory's states are an (K, n) array with K modes; got x of shape "
            f"{x.shape} and {mode.shape[0]} modes"
        )
    if mode.size and (mode.min() < 0 or mode.max() >= modes):
        raise ValueError(f"the trajectory's modes are indices 0..{modes - 1}")
    return x[:, list(pair)], mode


def _goal_segments(goal: np.ndarray, x0: float, dx: float, y0: float, dy: float):
    """The sides between a goal cell and one that is not (or the edge), as segments."""
    ny, nx = goal.shape
    g = np.zeros((ny + 2, nx + 2), dtype=bool)
    g[1:-1, 1:-1] = goal
    segs = []
    # Vertical sides: between columns ix - 1 and ix (ix = 0..nx), at rows iy.
    iy, ix = np.nonzero(g[1:-1, :-1] != g[1:-1, 1:])
    for r, c in zip(iy, ix):
        segs.append([(x0 + c * dx, y0 + r * dy), (x0 + c * dx, y0 + (r + 1) * dy)])
    iy, ix = np.nonzero(g[:-1, 1:-1] != g[1:, 1:-1])
    for r, c in zip(iy, ix):
        segs.append([(x0 + c * dx, y0 + r * dy), (x0 + (c + 1) * dx, y0 + r * dy)])
    return segs


def plot(
    ctl,
    ax=None,
    *,
    trajectory: Any = None,
    spec: Any = None,
    axes: Optional[Sequence[str]] = None,
    at: Optional[Dict[str, float]] = None,
    panel: Any = None,
    legend: bool = True,
):
    """Draws the controller map (see ``swc.Controller.plot``) and returns the Axes."""
    plt = _pyplot()
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Rectangle

    m = ctl._map(spec, None if axes is None else list(axes), at)
    panels: List[Dict[str, Any]] = m["panels"]
    if panel is not None:
        if isinstance(panel, str):
            names = [p["caption"] for p in panels]
            if panel not in names:
                raise ValueError(f"no panel {panel!r}; the panels are {names}")
            panels = [panels[names.index(panel)]]
        else:
            if not 0 <= int(panel) < len(panels):
                raise ValueError(f"no panel {panel}; there are {len(panels)} (0..{len(panels) - 1})")
            panels = [panels[int(panel)]]
    if ax is None:
        cols = min(len(panels), 3)
        rows = -(-len(panels) // cols)
        fig, grid = plt.subplots(rows, cols, figsize=(6.8 * cols, 5.6 * rows), squeeze=False)
        axs = list(grid.ravel())
        for extra in axs[len(panels):]:
            extra.set_visible(False)
        axs = axs[: len(panels)]
        if len(panels) > 1:
            fig.suptitle(m["title"])
    else:
        axs = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
        if len(axs) != len(panels):
            raise ValueError(
                f"this map has {len(panels)} panels ({', '.join(p['caption'] for p in panels)}): "
                f"give as many Axes, or choose one with panel="
            )
    pair = tuple(m["axes"])
    traj = None if trajectory is None else _trajectory_of(trajectory, pair, len(m["mode_rgb"]))
    (xa, xb), (ya, yb) = m["x_range"], m["y_range"]
    for a, p in zip(axs, panels):
        cells = p["cells"]
        ny, nx = cells.shape
        palette = np.array([c for _, c in p["classes"]], dtype=np.uint8).reshape(-1, 3)
        a.imshow(
            palette[cells],
            origin="lower",
            extent=(xa, xb, ya, yb),
            interpolation="nearest",
            aspect="auto",
        )
        handles = [
            Patch(facecolor=_rgb(c), edgecolor="black", linewidth=0.6, label=label)
            for label, c in p["classes"]
        ]
        dx, dy = (xb - xa) / nx, (yb - ya) / ny
        if nx <= OUTLINE_MAX[0] and ny <= OUTLINE_MAX[1]:
            # Cell outlines where the cells are large enough to see, as `swc plot` draws them.
            grid = [[(xa + i * dx, ya), (xa + i * dx, yb)] for i in range(1, nx)]
            grid += [[(xa, ya + j * dy), (xb, ya + j * dy)] for j in range(1, ny)]
            a.add_collection(LineCollection(grid, colors=[_rgb(CELL_OUTLINE)], linewidths=0.5))
        if m["goal"] is not None:
            goal, label = m["goal"]
            gc = _rgb(m["goal_rgb"])
            a.add_collection(
                LineCollection(
                    _goal_segments(goal, xa, dx, ya, dy), colors=[gc], linewidths=1.5,
                    linestyles=(0, (4, 3)),
                )
            )
            handles.append(Line2D([], [], color=gc, linestyle="--", label=label))
        shown = set()
        for kind, label, c, lo, hi in m["boxes"]:
            col = _rgb(c)
            a.add_patch(
                Rectangle(
                    lo, hi[0] - lo[0], hi[1] - lo[1], fill=False, edgecolor=col, linewidth=1.5,
                    hatch="///" if kind == "avoid" else None,
                )
            )
            if kind not in shown:
                shown.add(kind)
                handles.append(
                    Patch(facecolor="none", edgecolor=col, hatch="///" if kind == "avoid" else None,
                          label=label)
                )
        if traj is not None and len(traj[0]):
            pts, mode = traj
            segs = np.stack([pts[:-1], pts[1:]], axis=1)
            colours = [_rgb(m["mode_rgb"][k]) for k in mode[:-1]]
            a.add_collection(LineCollection(segs, colors=[(1, 1, 1, 0.4)], linewidths=3))
            a.add_collection(LineCollection(segs, colors=colours, linewidths=1, alpha=0.85))
            if len(pts) <= 400:
                a.scatter(pts[:, 0], pts[:, 1], s=2, c=[_rgb(m["mode_rgb"][k]) for k in mode],
                          zorder=3)
            # An arrowhead at every tenth of the run, towards the first later point a little
            # away (consecutive points of a dense run are too close for a direction).
            step = 0.01 * max(xb - xa, yb - ya)
            for k in range(1, 10):
                i = k * len(pts) // 10
                if i >= len(pts):
                    continue
                far = np.nonzero(np.hypot(*(pts[i:] - pts[i]).T) >= step)[0]
                if not far.size:
                    continue
                j = i + far[0]
                a.annotate("", xy=pts[j], xytext=pts[i],
                           arrowprops=dict(arrowstyle="-|>", color=_rgb(m["mode_rgb"][mode[i]]),
                                           lw=1, shrinkA=0, shrinkB=0, mutation_scale=14))
            a.plot(*pts[0], "o", markersize=9, markerfacecolor="white", markeredgecolor="black",
                   markeredgewidth=1.5, zorder=4)
            handles.append(Line2D([], [], marker="o", linestyle="", markerfacecolor="white",
                                  markeredgecolor="black", label="start"))
            for k in sorted(set(mode.tolist())):
                handles.append(Line2D([], [], color=_rgb(m["mode_rgb"][k]),
                                      label=f"trajectory, mode {ctl.modes[k]}"))
        a.set_xlim(xa, xb)
        a.set_ylim(ya, yb)
        a.set_xlabel(m["axis_titles"][0])
        a.set_ylabel(m["axis_titles"][1])
        one = len(panels) == 1
        a.set_title(f"{m['title']}\n{p['caption']}" if one else p["caption"], fontsize="medium")
        if legend:
            a.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3,
                     fontsize="small", frameon=False)
    if ax is None:
        axs[0].figure.tight_layout()
    return axs[0] if len(axs) == 1 else axs
