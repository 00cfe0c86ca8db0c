"""The figures of ``kicklab eval`` (matplotlib, headless): where the balls end, the mean
reward over an aim grid, the difference of two kicks' grids and joint angles over a kick."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from kicklab.episodes import EpisodeResult  # noqa: E402
from kicklab.evaluation import EVAL_DIRECTIONS, EVAL_DISTANCES  # noqa: E402
from kicklab.kickstats import MISS_DISTANCE  # noqa: E402

#: one colour per kick (first, vs)
COLOURS = ("tab:blue", "tab:orange")
FALL_COLOURS = ("navy", "darkred")
DPI = 100


def _save(fig, path: str | Path) -> None:
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=DPI)
    plt.close(fig)


# --- ball ends -------------------------------------------------------------------------------
def scatter(series: Sequence[tuple[str, list[EpisodeResult]]], path: str | Path,
            title: str = "", band: bool = False) -> None:
    """Ball ends in the kick frame (x forward, y left, m) per kick: standing kicks as dots,
    falls as crosses, the mean as a star; ``band`` outlines the multi-directional band."""
    fig, ax = plt.subplots(figsize=(8, 6))
    for i, (label, results) in enumerate(series):
        _scatter_one(ax, label, results, COLOURS[i % 2], FALL_COLOURS[i % 2])
    if band:
        _band(ax)
    ax.plot([0], [0], "o", ms=11, mfc="none", mec="black", mew=1.5, zorder=1,
            label="ball start")
    ax.set_xlabel("x: forward (m)")
    ax.set_ylabel("y: left (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.axhline(0, color="grey", lw=0.6)
    ax.set_title(title or "ball ends")
    ax.legend(loc="best", fontsize=8)
    _save(fig, path)


def _scatter_one(ax, label: str, results: list[EpisodeResult], colour: str,
                 fall_colour: str) -> None:
    ends = np.array([r.ball_end[:2] for r in results]).reshape(-1, 2)
    fell = np.array([r.fell for r in results], dtype=bool)
    up = ends[~fell]
    ax.scatter(up[:, 0], up[:, 1], s=10, color=colour, alpha=0.5, lw=0,
               label=f"{label}: no fall ({len(up)})")
    if fell.any():
        ax.scatter(ends[fell, 0], ends[fell, 1], s=22, marker="x", color=fall_colour,
                   lw=1.0, label=f"{label}: fell ({int(fell.sum())})")
    if len(ends):
        mx, my = ends.mean(axis=0)
        misses = int(sum(r.distance < MISS_DISTANCE for r in results))
        ax.scatter([mx], [my], s=220, marker="*", color=colour, edgecolor="black", lw=1.0,
                   zorder=5, label=f"{label}: mean ({mx:.2f}, {my:+.2f}) m; {misses} missed "
                                   f"(< {MISS_DISTANCE:g} m)")


def _band(ax) -> None:
    """Outline of the evaluation band of multi-directional kicks (direction x distance)."""
    a = np.radians(np.linspace(*EVAL_DIRECTIONS, 61))
    near, far = EVAL_DISTANCES
    xs = np.concatenate([near * np.cos(a), far * np.cos(a[::-1]), [near * np.cos(a[0])]])
    ys = np.concatenate([near * np.sin(a), far * np.sin(a[::-1]), [near * np.sin(a[0])]])
    ax.plot(xs, ys, "--", color="grey", lw=1.0,
            label=f"desired band ({EVAL_DIRECTIONS[0]:g}..{EVAL_DIRECTIONS[1]:g} deg, "
                  f"{near:g}..{far:g} m)")


# --- aim grids -------------------------------------------------------------------------------
def _edges(centres: Sequence[float], default: float) -> np.ndarray:
    """Cell edges around sorted cell centres (``default`` wide for a single centre)."""
    c = np.asarray(centres, dtype=float)
    if len(c) == 1:
        return np.array([c[0] - default / 2, c[0] + default / 2])
    mid = (c[1:] + c[:-1]) / 2
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def _cells(ax, values: np.ndarray, directions, distances, cmap, vmin, vmax, fmt: str):
    mesh = ax.pcolormesh(_edges(directions, 10.0), _edges(distances, 1.0),
                         np.ma.masked_invalid(values), cmap=cmap, vmin=vmin, vmax=vmax)
    for j, b in enumerate(distances):
        for i, a in enumerate(directions):
            v = values[j, i]
            text = "n/a" if math.isnan(v) else format(v, fmt)
            ax.text(a, b, text, ha="center", va="center", fontsize=8,
                    color="black" if math.isnan(v) else _ink(mesh, v))
    ax.set_xticks(list(directions))
    ax.set_yticks(list(distances))
    ax.set_xlabel("desired direction (deg, + left)")
    ax.set_ylabel("desired distance (m)")
    ax.set_facecolor("lightgrey")
    return mesh


def _ink(mesh, value: float) -> str:
    """Black or white text, whichever reads on the cell's colour."""
    r, g, b, _ = mesh.cmap(mesh.norm(value))
    return "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "white"


def _limits(matrices: Sequence[np.ndarray]) -> tuple[float, float]:
    finite = np.concatenate([m[np.isfinite(m)] for m in matrices])
    if finite.size == 0:
        return 0.0, 1.0
    lo, hi = float(finite.min()), float(finite.max())
    return (lo, hi) if hi > lo else (lo - 0.5, hi + 0.5)


def _format(matrices: Sequence[np.ndarray], sign: str = "") -> str:
    """A cell label format: one decimal for values in the tens, else two."""
    finite = np.concatenate([m[np.isfinite(m)] for m in matrices])
    return f"{sign}.1f" if finite.size and np.abs(finite).max() >= 10 else f"{sign}.2f"


GREY_NOTE = "grey (n/a): no valid episode in the cell"


def _figure_size(directions: Sequence[float], distances: Sequence[float], panels: int = 1):
    return (0.8 + (1.2 + 0.75 * max(len(directions), 4)) * panels + 1.0,
            2.2 + 0.55 * max(len(distances), 4))


def _note(fig, matrices: Sequence[np.ndarray], text: str) -> None:
    """The grey-cell note under the figure, only when a cell has no value."""
    if any(np.isnan(m).any() for m in matrices):
        fig.supxlabel(text, fontsize=8, color="dimgrey")


def reward_heatmaps(items: Sequence[tuple[str, list[list[float]]]], directions: Sequence[float],
                    distances: Sequence[float], path: str | Path, subtitle: str = "") -> None:
    """Mean reward per (desired direction, distance) cell, one panel per kick, one scale."""
    matrices = [np.asarray(m, dtype=float) for _, m in items]
    vmin, vmax = _limits(matrices)
    fmt = _format(matrices)
    fig, axes = plt.subplots(1, len(items), squeeze=False, layout="constrained",
                             figsize=_figure_size(directions, distances, len(items)))
    for ax, (label, _), m in zip(axes[0], items, matrices):
        mesh = _cells(ax, m, directions, distances, "viridis", vmin, vmax, fmt)
        ax.set_title(label)
    fig.colorbar(mesh, ax=list(axes[0]), label="mean episode reward")
    fig.suptitle(f"mean episode reward per desired direction x distance{subtitle}")
    _note(fig, matrices, GREY_NOTE)
    fig.savefig(path, format="png", dpi=DPI)
    plt.close(fig)


def difference_heatmap(diff: list[list[float]], directions: Sequence[float],
                       distances: Sequence[float], path: str | Path, title: str,
                       subtitle: str = "") -> None:
    """Mean reward of the first kick minus the second's, per cell (red: first better)."""
    m = np.asarray(diff, dtype=float)
    finite = m[np.isfinite(m)]
    span = float(np.abs(finite).max()) if finite.size and np.abs(finite).max() > 0 else 1.0
    fig, ax = plt.subplots(layout="constrained", figsize=_figure_size(directions, distances))
    mesh = _cells(ax, m, directions, distances, "RdBu_r", -span, span, _format([m], "+"))
    fig.suptitle(f"mean reward difference {title}{subtitle}\nred: the first kick is better, "
                 "blue: the second")
    fig.colorbar(mesh, ax=ax, label="mean reward difference")
    _note(fig, [m], GREY_NOTE + " of either kick")
    fig.savefig(path, format="png", dpi=DPI)
    plt.close(fig)


# --- joint angles ----------------------------------------------------------------------------
def joint_traces(traces, path: str | Path) -> None:
    """Joint angles (deg) over the cycles around the kick, per ``kicklab.traces.JointTrace``;
    the learning cycles shaded, the ball contact of each trace as a dashed line."""
    fig, axes = plt.subplots(len(traces), 1, figsize=(9, 1.5 + 3.5 * len(traces)), sharex=True,
                             squeeze=False)
    colour = {j: f"C{i}" for i, j in enumerate(dict.fromkeys(j for t in traces for j in t.joints))}
    for ax, trace in zip(axes[:, 0], traces):
        _trace_panel(ax, trace, colour)
    axes[-1, 0].set_xlabel("cycles since the kick's trigger (20 ms each)")
    _save(fig, path)


def _trace_panel(ax, trace, colour: dict[str, str]) -> None:
    """One trace's joints, its learning cycles shaded and its ball contact dashed."""
    for j, joint in enumerate(trace.joints):
        ax.plot(trace.cycles, trace.angles_deg[:, j], "-", marker=".", ms=3,
                color=colour[joint], label=joint)
    if trace.contact_cycle is not None:
        ax.axvline(trace.contact_cycle, color="black", ls="--", lw=1.2,
                   label=f"ball contact (cycle {trace.contact_cycle})")
    else:
        ax.plot([], [], " ", label="the ball was not hit")
    ax.axvspan(0, trace.kick_cycles, color="gold", alpha=0.15,
               label=f"the kick's {trace.kick_cycles} learning cycles")
    ax.set_ylabel("joint angle (deg)")
    ax.set_title(f"{trace.label} (seed {trace.seed:,})", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
