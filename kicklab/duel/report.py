"""A duel's files: ``games.csv`` (or ``attempts.csv``), ``summary.json`` and the goal-difference
histogram, each written atomically."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from pathlib import Path

from kicklab.atomic import write_text, write_with


def json_values(value):
    """nan as None and floats to 6 decimals, recursively (JSON has no nan)."""
    if isinstance(value, dict):
        return {k: json_values(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_values(v) for v in value]
    if isinstance(value, float):
        return None if math.isnan(value) else round(value, 6)
    return value


def write_rows(path: Path, rows: Sequence[dict]) -> None:
    """A CSV file of ``rows`` (dicts with the same keys), atomically."""
    buf = io.StringIO()
    if rows:
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    write_text(path, buf.getvalue())


def write_summary(path: Path, summary: dict) -> None:
    """``summary.json``, atomically."""
    write_text(path, json.dumps(json_values(summary), indent=2) + "\n")


def histogram(differences: Sequence[int], labels: tuple[str, str], path: Path) -> None:
    """A histogram of per-game goal differences (A - B) as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lo, hi = min([*differences, -1]), max([*differences, 1])
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.hist(differences, bins=[b - 0.5 for b in range(lo, hi + 2)], color="tab:blue",
            edgecolor="white")
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlabel(f"goals {labels[0]} - goals {labels[1]} per game")
    ax.set_ylabel("games")
    ax.set_title(f"{labels[0]} vs {labels[1]}: {len(differences)} games")
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=100)
    plt.close(fig)


def write_games(out: Path, games, summary: dict, labels: tuple[str, str]) -> list[str]:
    """games.csv, summary.json and goal-difference.png of a series; the names written."""
    out.mkdir(parents=True, exist_ok=True)
    write_rows(out / "games.csv", [g.row() for g in games])
    write_summary(out / "summary.json", summary)
    write_with(out / "goal-difference.png",
               lambda tmp: histogram([g.difference for g in games], labels, tmp))
    return ["games.csv", "summary.json", "goal-difference.png"]


def write_attempts(out: Path, results, summary: dict) -> list[str]:
    """attempts.csv and summary.json of a challenge; the names written."""
    out.mkdir(parents=True, exist_ok=True)
    write_rows(out / "attempts.csv", [r.row() for rows in results for r in rows])
    write_summary(out / "summary.json", summary)
    return ["attempts.csv", "summary.json"]
