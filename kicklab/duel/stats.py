"""A series' figures: goals per game with 95 % intervals, won/tied/lost, and a paired test.

The test is the Wilcoxon signed-rank test (two-sided) on the per-seed-pair goal
differences (A - B summed over the pair's two games; pairs with difference 0 dropped), with
the sign test on the same pairs beside it.  Only complete pairs enter the tests.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import stats as sps

from kicklab.duel.series import DuelGame

TEST_NAME = ("Wilcoxon signed-rank, two-sided, on the per-seed-pair goal differences "
             "(pairs of difference 0 dropped)")
LEVEL = 0.95


def mean_ci(values: Sequence[float], level: float = LEVEL) -> dict:
    """Mean and its t interval at ``level`` (nan interval below two values)."""
    v = np.asarray(values, dtype=float)
    if len(v) == 0:
        return {"mean": math.nan, "ci95": [math.nan, math.nan]}
    m = float(v.mean())
    if len(v) < 2:
        return {"mean": m, "ci95": [math.nan, math.nan]}
    half = float(sps.t.ppf(0.5 + level / 2, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v)))
    return {"mean": m, "ci95": [m - half, m + half]}


def pair_differences(games: Sequence[DuelGame]) -> list[int]:
    """A - B goals summed over each complete seed pair, in seed order."""
    by_seed: dict[int, list[DuelGame]] = {}
    for g in games:
        by_seed.setdefault(g.seed, []).append(g)
    return [sum(g.difference for g in pair) for _, pair in sorted(by_seed.items())
            if len(pair) == 2]


def paired_test(differences: Sequence[int]) -> dict:
    """The Wilcoxon signed-rank and sign tests of the pair differences (p 1 when no pair
    differs)."""
    d = np.asarray(differences, dtype=float)
    nonzero = d[d != 0]
    out = {"name": TEST_NAME, "pairs": len(d), "nonzero_pairs": int(len(nonzero)),
           "pairs_a_ahead": int((d > 0).sum()), "pairs_b_ahead": int((d < 0).sum())}
    if len(nonzero) == 0:
        return {**out, "statistic": math.nan, "p_value": 1.0, "sign_test_p": 1.0}
    w = sps.wilcoxon(nonzero, zero_method="wilcox", alternative="two-sided")
    sign = sps.binomtest(int((nonzero > 0).sum()), len(nonzero), 0.5).pvalue
    return {**out, "statistic": float(w.statistic), "p_value": float(w.pvalue),
            "sign_test_p": float(sign)}


def per_game(games: Sequence[DuelGame], name: str) -> list[float]:
    """One field of every game."""
    return [float(getattr(g, name)) for g in games]


def summarise(games: Sequence[DuelGame], alpha: float = 0.05) -> dict:
    """The series' figures (JSON values; nan where undefined)."""
    diffs = [g.difference for g in games]
    test = paired_test(pair_differences(games))
    return {"games": len(games),
            "goals_per_game": {"a": mean_ci(per_game(games, "goals_a")),
                               "b": mean_ci(per_game(games, "goals_b"))},
            "goal_difference": mean_ci(diffs),
            "won": sum(d > 0 for d in diffs), "tied": sum(d == 0 for d in diffs),
            "lost": sum(d < 0 for d in diffs),
            "kicks_per_game": {"a": mean_ci(per_game(games, "kicks_a"))["mean"],
                               "b": mean_ci(per_game(games, "kicks_b"))["mean"]},
            "falls_per_game": {"a": mean_ci(per_game(games, "falls_a"))["mean"],
                               "b": mean_ci(per_game(games, "falls_b"))["mean"]},
            "shots_per_game": {"a": mean_ci(per_game(games, "shots_a"))["mean"],
                               "b": mean_ci(per_game(games, "shots_b"))["mean"]},
            "contests_per_game": mean_ci(per_game(games, "contests"))["mean"],
            "test": test, "significant": bool(test["p_value"] < alpha), "alpha": alpha}
