"""Figures of kickable-area maps: a kick's map (reward and falls) and two kicks compared.

Axes are in cm relative to the ball: x behind the ball (horizontal), y lateral (vertical,
+ = to the robot's left).  The training rectangle is drawn dashed; the cells that pass the
threshold are outlined; grey cells had no valid kick (the walk-in never triggered there).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from kicklab.area import AreaMap  # noqa: E402

CM = 100.0
OUTLINE_COLOURS = ("red", "cyan")
NO_KICK = "0.8"  #: the colour of cells without a valid kick (the walk-in never triggered)


def _edges(values, step: float) -> np.ndarray:
    """Cell edges (cm) of evenly spaced centres (m)."""
    v = np.asarray(values, dtype=float)
    return np.append(v - step / 2, v[-1] + step / 2) * CM


def outline_segments(mask: np.ndarray, x_edges: np.ndarray, y_edges: np.ndarray) -> list:
    """Line segments along the border of the True cells of ``mask`` (shape (nx, ny))."""
    padded = np.pad(mask.astype(bool), 1)
    segments = []
    for i in range(mask.shape[0]):
        for j in range(mask.shape[1]):
            if not mask[i, j]:
                continue
            x0, x1, y0, y1 = x_edges[i], x_edges[i + 1], y_edges[j], y_edges[j + 1]
            pi, pj = i + 1, j + 1
            if not padded[pi - 1, pj]:
                segments.append([(x0, y0), (x0, y1)])
            if not padded[pi + 1, pj]:
                segments.append([(x1, y0), (x1, y1)])
            if not padded[pi, pj - 1]:
                segments.append([(x0, y0), (x1, y0)])
            if not padded[pi, pj + 1]:
                segments.append([(x0, y1), (x1, y1)])
    return segments


def _rectangle(ax, amap: AreaMap) -> None:
    (x0, x1), (y0, y1) = amap.rectangle
    ax.add_patch(Rectangle((x0 * CM, y0 * CM), (x1 - x0) * CM, (y1 - y0) * CM, fill=False,
                           ls="--", lw=1.6, ec="white"))
    ax.add_patch(Rectangle((x0 * CM, y0 * CM), (x1 - x0) * CM, (y1 - y0) * CM, fill=False,
                           ls=(3, (3, 3)), lw=1.6, ec="black", label="training starts"))


def _panel(ax, amap: AreaMap, values: np.ndarray, cmap: str, label: str, vmin=None, vmax=None):
    """A heatmap of per-cell ``values`` on ``ax``; returns the mappable."""
    g = amap.grid
    xe, ye = _edges(g.xs, g.step_x), _edges(g.ys, g.step_y)
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(values).T, cmap=cmap, vmin=vmin,
                         vmax=vmax, shading="flat")
    none = np.where(np.isnan(amap.rewards()), 1.0, np.nan)
    ax.pcolormesh(xe, ye, np.ma.masked_invalid(none).T, cmap=ListedColormap([NO_KICK]),
                  shading="flat")
    ax.figure.colorbar(mesh, ax=ax, label=label)
    ax.set_xlabel("torso start x relative to the ball (cm, - = behind)")
    ax.set_ylabel("torso start y (cm, + = left)")
    (x0, x1), (y0, y1) = amap.rectangle
    ax.set_xlim(min(xe[0], x0 * CM) - 1, max(xe[-1], x1 * CM) + 1)
    ax.set_ylim(min(ye[0], y0 * CM) - 1, max(ye[-1], y1 * CM) + 1)
    ax.set_aspect("equal")
    return mesh


def _legend(ax) -> None:
    ax.add_patch(Rectangle((0, 0), 0, 0, fc=NO_KICK, ec="none", label="no valid kick"))
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=8,
              frameon=False)


def _outline(ax, amap: AreaMap, reward: float, colour: str, style: str, label: str) -> None:
    g = amap.grid
    segs = outline_segments(amap.passing(reward), _edges(g.xs, g.step_x), _edges(g.ys, g.step_y))
    ax.add_collection(LineCollection(segs, colors=colour, linewidths=2.2, linestyles=style,
                                     label=label))


def area_figure(amap: AreaMap, reward: float, path: str | Path, title: str = "") -> None:
    """Write a kick's map as a PNG: mean reward per start (passing cells outlined) and falls
    per 100 kicks, the training rectangle on both."""
    fig, (ax_r, ax_f) = plt.subplots(1, 2, figsize=(12, 5.2), constrained_layout=True)
    _panel(ax_r, amap, amap.rewards(), "viridis", "mean reward")
    _outline(ax_r, amap, reward, "red", "solid", f"mean reward >= {reward:.3g}")
    _rectangle(ax_r, amap)
    n = amap.grid.per_cell
    ax_r.set_title(f"mean reward ({n} kick{'s' if n > 1 else ''} per cell)")
    _legend(ax_r)
    _panel(ax_f, amap, amap.falls(), "Reds", "falls per 100 kicks", vmin=0, vmax=100)
    _outline(ax_f, amap, reward, "blue", "solid", "passes the threshold")
    _rectangle(ax_f, amap)
    _legend(ax_f)
    ax_f.set_title("falls per 100 kicks")
    fig.suptitle(title or f"kickable area of {amap.kick.ref} ({amap.kick.robot})")
    fig.savefig(path, dpi=110, format="png", bbox_inches="tight")
    plt.close(fig)


def vs_figure(first: AreaMap, other: AreaMap, reward: float, path: str | Path) -> None:
    """Write two kicks' reward maps side by side (one colour scale), each with both kicks'
    passing outlines and the training rectangle, as a PNG."""
    both = np.concatenate([first.rewards().ravel(), other.rewards().ravel()])
    vmin, vmax = (np.nanmin(both), np.nanmax(both)) if np.isfinite(both).any() else (0, 1)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.2), constrained_layout=True)
    for ax, amap in zip(axes, (first, other)):
        _panel(ax, amap, amap.rewards(), "viridis", "mean reward", vmin, vmax)
        for m, colour, style in ((first, OUTLINE_COLOURS[0], "solid"),
                                 (other, OUTLINE_COLOURS[1], "dashed")):
            _outline(ax, m, reward, colour, style, f"{m.kick.ref} >= {reward:.3g}")
        _rectangle(ax, amap)
        ax.set_title(f"{amap.kick.ref}: mean reward")
        _legend(ax)
    fig.suptitle(f"kickable area: {first.kick.ref} vs {other.kick.ref} ({first.kick.robot})")
    fig.savefig(path, dpi=110, format="png", bbox_inches="tight")
    plt.close(fig)
