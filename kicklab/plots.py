"""Plots (matplotlib, headless): training curves."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def training_curve(rows: list[dict[str, float]], path: str | Path, title: str = "") -> None:
    """Mean reward, kick distance and falls per update, against wall time and against steps."""
    hours = [r["wall_s"] / 3600.0 for r in rows]
    steps = [r["steps"] / 1e6 for r in rows]
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharey="row")
    for col, (x, label) in enumerate(((hours, "wall time (h)"), (steps, "steps (millions)"))):
        top, bottom = axes[0][col], axes[1][col]
        top.plot(x, [r["mean_reward"] for r in rows], color="tab:blue")
        top.set_ylabel("mean episode reward" if col == 0 else "")
        bottom.plot(x, [r["mean_distance"] for r in rows], color="tab:green", label="distance")
        bottom.set_ylabel("mean kick distance (m)" if col == 0 else "")
        bottom.set_xlabel(label)
        falls = bottom.twinx()
        falls.plot(x, [r["falls_per_100"] for r in rows], color="tab:red", alpha=0.5)
        falls.set_ylim(0, 100)
        if col == 1:
            falls.set_ylabel("falls per 100 (red)")
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=90)
    plt.close(fig)
