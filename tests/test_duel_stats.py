"""The duel's figures: intervals, won/tied/lost and the paired test."""

from __future__ import annotations

import math

import pytest

from kicklab.duel.series import DuelGame, schedule
from kicklab.duel.stats import mean_ci, pair_differences, paired_test, summarise


def game(seed: int, index: int, a: int, b: int) -> DuelGame:
    """A game of the given score (other counts zero)."""
    return DuelGame(seed, index, "left" if index == 0 else "right", a, b, 0, 0, 0, 0, 0, 0, 0)


def test_schedule_plays_each_seed_twice_sides_swapped():
    """Games come in pairs: the same seed, game 0 then game 1."""
    assert schedule(5, 0) == [(0, 0), (0, 1), (1, 0), (1, 1), (2, 0)]


def test_pair_differences_use_complete_pairs_only():
    """A pair's difference sums both games; a lone game of an unfinished pair is left out."""
    games = [game(0, 0, 2, 1), game(0, 1, 0, 0), game(1, 0, 0, 3)]
    assert pair_differences(games) == [1]


def test_no_difference_is_not_significant():
    """All pairs level: p = 1."""
    assert paired_test([0, 0, 0])["p_value"] == 1.0


def test_a_clear_difference_is_significant():
    """Twenty pairs all won by A: p well below 0.05 (Wilcoxon and sign test)."""
    t = paired_test([1] * 20)
    assert t["p_value"] < 1e-3 and t["sign_test_p"] < 1e-3


def test_mean_ci_is_the_t_interval():
    """The 95 % interval of 0, 2 is 1 +- t(0.975, 1) * 1 / 1 ... ; a single value has none."""
    ci = mean_ci([0.0, 2.0])
    assert ci["mean"] == 1.0
    assert ci["ci95"][1] - 1.0 == pytest.approx(12.7062047, rel=1e-6)
    assert math.isnan(mean_ci([1.0])["ci95"][0])


def test_summary_counts_won_tied_lost():
    """Won/tied/lost count games by A's goal difference."""
    s = summarise([game(0, 0, 2, 1), game(0, 1, 1, 1), game(1, 0, 0, 3), game(1, 1, 0, 1)])
    assert (s["won"], s["tied"], s["lost"]) == (1, 1, 2)
    assert s["goals_per_game"]["a"]["mean"] == pytest.approx(0.75)
