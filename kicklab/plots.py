"""Plots (matplotlib, headless): training curves."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

#: (largest value shown in this unit, divisor, axis label), smallest unit first
TIME_UNITS = ((120.0, 1.0, "wall time (s)"), (7200.0, 60.0, "wall time (min)"),
              (float("inf"), 3600.0, "wall time (h)"))
STEP_UNITS = ((2e4, 1.0, "steps"), (2e6, 1e3, "steps (thousands)"),
              (float("inf"), 1e6, "steps (millions)"))


def scaled_axis(values: list[float], units=TIME_UNITS) -> tuple[list[float], str]:
    """``values`` in the unit of ``units`` that reads best for their range, and the axis
    label: a 5-minute run is not a strip of ticks at 0.00-0.08 h."""
    largest = max(values, default=0.0)
    _, divisor, label = next(u for u in units if largest <= u[0])
    return [v / divisor for v in values], label


def training_curve(rows: list[dict[str, float]], path: str | Path, title: str = "") -> None:
    """Mean reward, kick distance and falls per update, against wall time and against steps."""
    times = scaled_axis([r["wall_s"] for r in rows], TIME_UNITS)
    steps = scaled_axis([r["steps"] for r in rows], STEP_UNITS)
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharey="row")
    for col, (x, label) in enumerate((times, steps)):
        _panels(axes[0][col], axes[1][col], x, rows, first=col == 0)
        axes[1][col].set_xlabel(label)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=90)
    plt.close(fig)


def _panels(top, bottom, x: list[float], rows: list[dict[str, float]], first: bool) -> None:
    """Reward above; distance and (right axis) falls below, each panel with its legend."""
    marker = "o" if len(x) < 20 else None  # a short run's few points stay visible
    top.plot(x, [r["mean_reward"] for r in rows], color="tab:blue", marker=marker,
             label="mean episode reward")
    distance, = bottom.plot(x, [r["mean_distance"] for r in rows], color="tab:green",
                            marker=marker, label="mean kick distance (m)")
    falls_ax = bottom.twinx()
    falls, = falls_ax.plot(x, [r["falls_per_100"] for r in rows], color="tab:red", alpha=0.6,
                           marker=marker, label="falls per 100 (right axis)")
    falls_ax.set_ylim(0, 100)
    if first:
        top.set_ylabel("mean episode reward")
        bottom.set_ylabel("mean kick distance (m)")
    else:
        falls_ax.set_ylabel("falls per 100")
    top.legend(loc="lower right", fontsize=8)
    bottom.legend(handles=[distance, falls], loc="upper left", fontsize=8)
    for ax in (top, bottom):
        ax.grid(alpha=0.3)


def replay_traces(sim, real, path: str | Path, title: str = "") -> None:
    """kicklab's replay (``sim``) and SimSpark's recording (``real``, or None) of one command
    log side by side: torso height, lateral position and yaw, the most-moving leg joints,
    the ball's path and speed (``kicklab.replay.Trace``s)."""
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5))
    traces = [("kicklab", sim, "-")] + ([("SimSpark", real, "--")] if real is not None else [])
    joints = _moving_leg_joints(real if real is not None else sim)
    panels = (("torso height (m)", lambda t: [t.torso[:, 2]]),
              ("torso lateral y (m)", lambda t: [t.torso[:, 1]]),
              ("torso yaw (deg)", lambda t: [t.torso_yaw_deg]),
              ("leg joints (deg)", lambda t: [t.joints_deg[:, j] for j, _ in joints]),
              ("ball height (m)", lambda t: [t.ball[:, 2]]),
              ("ball speed (m/s)", lambda t: [t.ball_speeds()]))
    for ax, (label, series) in zip(axes.flat, panels):
        for who, trace, style in traces:
            for k, y in enumerate(series(trace)):
                name = f"{who} {joints[k][1]}" if label.startswith("leg") else who
                ax.plot(trace.rows, y, style, color=f"C{k}", lw=1.2, label=name)
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("row (20 ms cycles)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=90)
    plt.close(fig)


def _moving_leg_joints(trace, count: int = 3) -> list[tuple[int, str]]:
    """(column, name) of the leg joints that move most in ``trace``."""
    legs = [(i, name) for i, name in enumerate(trace.joint_names) if "lj" in name]
    spans = [np.ptp(trace.joints_deg[:, i]) for i, _ in legs]
    return [legs[k] for k in np.argsort(spans)[::-1][:count]]
