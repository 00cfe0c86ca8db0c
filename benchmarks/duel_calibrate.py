"""Calibrate the duel's free modelled parameters against the paper's games (section V-F).

    python benchmarks/duel_calibrate.py [--games 60] [--check 200]

The reference is a duel of two paper-like kicks: kicklab's ``ppo`` records stretched to the
paper's PPO kick (median ``PAPER_PPO_M``) against the ``keyframe`` records stretched to its
genetic kick (slightly shorter, ``PAPER_GENETIC_M``), eleven a side, 10 minutes.  The paper's
200 such games scored 0.665 + 0.385 = 1.05 goals per game, both sides together.  A grid over
the contest rule's strength (``duel_lead_s``), the goalkeeper's dive reach
(``keeper_reach``) and the shot range margin (``shot_margin``) is played on the same seeds
(common random numbers); the point whose total goal rate lies nearest 1.05, among those with
``KICKS_BAND`` kicks per team per game, is checked over ``--check`` games.  Only the total
goal rate is fitted: which kick wins is not.
"""

from __future__ import annotations

import argparse
import itertools
from dataclasses import replace

import numpy as np

from kicklab.duel import duel_kicks
from kicklab.duel.kickmodel import kick_model
from kicklab.duel.params import GameParams
from kicklab.duel.records import load_records, stretch_to
from kicklab.duel.series import play_series

#: the paper's kicks (section V-C, Fig. 7): PPO ~8.5 m; the genetic kick slightly shorter
PAPER_PPO_M, PAPER_GENETIC_M = 8.5, 7.5
#: the paper's goals per game (section V-F: PPO 0.665, genetic 0.385), both sides together
PAPER_GOALS = 0.665 + 0.385
#: kicks per team per game a RoboCup 3D team plausibly makes
KICKS_BAND = (15.0, 60.0)
GRID = {"duel_lead_s": (1.0, 2.0), "keeper_reach": (0.2, 0.3, 0.4, 0.5),
        "shot_margin": (1.0, 2.0, 3.0)}


def reference_records() -> list:
    """(the paper-like PPO kick's, the paper-like genetic kick's) records."""
    ppo, keyframe = duel_kicks("ppo", "keyframe")
    return [stretch_to(load_records(ppo, workers=1), PAPER_PPO_M),
            stretch_to(load_records(keyframe, workers=1), PAPER_GENETIC_M)]


def figures(records, params: GameParams, games: int) -> dict:
    """The reference duel's goals (each side, total), kicks per team and contests per game."""
    models = [kick_model(r, params) for r in records]
    played, _ = play_series(models, games, 0, params, workers=1)
    a = np.mean([g.goals_a for g in played])
    b = np.mean([g.goals_b for g in played])
    kicks = np.mean([(g.kicks_a + g.kicks_b) / 2 for g in played])
    return {"a": float(a), "b": float(b), "total": float(a + b), "kicks": float(kicks),
            "contests": float(np.mean([g.contests for g in played]))}


def grid_points() -> list[dict]:
    """Every combination of ``GRID``'s values."""
    return [dict(zip(GRID, v)) for v in itertools.product(*GRID.values())]


def best(rows: list[tuple[dict, dict]]) -> tuple[dict, dict]:
    """The row nearest ``PAPER_GOALS`` among those with kicks in ``KICKS_BAND`` (all if
    none is)."""
    ok = [r for r in rows if KICKS_BAND[0] <= r[1]["kicks"] <= KICKS_BAND[1]] or rows
    return min(ok, key=lambda r: abs(r[1]["total"] - PAPER_GOALS))


def show(point: dict, f: dict) -> str:
    """One grid point's line."""
    values = " ".join(f"{k}={v:g}" for k, v in point.items())
    return (f"{values}: goals {f['a']:.3f} + {f['b']:.3f} = {f['total']:.3f}, kicks per team "
            f"{f['kicks']:.1f}, contests {f['contests']:.1f}")


def main() -> None:
    """Play the grid, print every point, then check the best over more games."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", type=int, default=60)
    ap.add_argument("--check", type=int, default=200)
    args = ap.parse_args()
    records, base = reference_records(), GameParams()
    rows = []
    for point in grid_points():
        rows.append((point, figures(records, replace(base, **point), args.games)))
        print(show(*rows[-1]), flush=True)
    point, _ = best(rows)
    f = figures(records, replace(base, **point), args.check)
    print(f"best over {args.check} games: {show(point, f)}; residual "
          f"{f['total'] - PAPER_GOALS:+.3f} goals per game (paper {PAPER_GOALS:.2f})")


if __name__ == "__main__":
    main()
