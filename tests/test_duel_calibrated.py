"""Invariants of the calibrated duel game: kicks happen as often as in RoboCup 3D games,
aims use what a team knows of its kick, and a longer kick scores more (synthetic records)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kicklab.duel.game import CHASE_BEHIND, Game, play_game, team_kicks
from kicklab.duel.kickmodel import kick_model, mean_direction
from kicklab.duel.params import GameParams
from kicklab.duel.records import median_distance, stretch_to
from kicklab.duel.series import play_series
from tests.test_duel_game import synthetic

FULL = GameParams()


@pytest.fixture(scope="module")
def long_kick():
    """A paper-like straight kick: 8.5 m +- 1 m."""
    return kick_model(synthetic("long", 8.5), FULL)


def test_reference_kick_plays_tens_of_kicks_per_team(long_kick):
    """Eleven a side, 10 minutes: 15..60 kicks per team per game, more kicks than duels."""
    results = [play_game(s, (team_kicks(11, 0, 0),) * 2, [long_kick], FULL) for s in range(4)]
    kicks = np.mean([r.kicks for r in results])
    assert 15 <= kicks <= 60
    assert np.mean([r.contests for r in results]) < 2 * kicks


def test_longer_kick_scores_more():
    """A team kicking 8.5 m outscores the same team kicking 5 m."""
    models = [kick_model(synthetic("long", 8.5), FULL), kick_model(synthetic("short", 5.0), FULL)]
    games, _ = play_series(models, 24, 0, FULL, workers=1)
    assert sum(g.goals_a for g in games) > sum(g.goals_b for g in games)


def test_approach_walk_covers_the_turn():
    """Walking to the ball turns at approach_turn x turn speed; only the rest is left."""
    g = Game(0, (team_kicks(2, 0, 0),) * 2, [kick_model(synthetic())], GameParams(players=2))
    walk = 90.0 / (g.p.approach_turn * g.p.turn_speed_deg)
    assert g.turn_left(90.0, walk) == 0.0
    assert g.turn_left(180.0, 0.0) == pytest.approx(180.0 / g.p.turn_speed_deg)
    assert g.turn_left(180.0, walk) == pytest.approx(90.0 / g.p.turn_speed_deg)


def test_straight_kick_aims_off_its_mean_direction():
    """A kick whose balls go 10 deg left is aimed 10 deg right of its target."""
    rec = synthetic()
    d, a = np.hypot(*rec.ends.T), math.radians(10.0)
    rec.table[:, 4], rec.table[:, 5] = d * math.cos(a), d * math.sin(a)
    m = kick_model(rec)
    assert m.offset == pytest.approx(a)
    assert mean_direction(np.zeros((0, 2))) == 0.0
    g = Game(0, (team_kicks(2, 0, 0),) * 2, [m], GameParams(players=2))
    g.kickoff(0)
    g.pos[0, 0] = (-1.0, 0.0)
    heading, _, _ = g.aim(0, 0, m, np.array([5.0, 0.0]), 5.0)
    assert heading == pytest.approx(-a)


def test_duel_winner_keeps_the_ball():
    """After a contest the winner stands at the ball, behind it by the chasing gap."""
    g = Game(1, (team_kicks(2, 0, 0),) * 2, [kick_model(synthetic())], GameParams(players=2))
    g.kickoff(0)
    g.pos[:, 0] = g.ball
    g.scramble(0, 0, 0.0)
    gaps = np.hypot(*(g.pos[:, 0] - g.ball).T)
    assert g.result.contests == 1 and gaps.min() == pytest.approx(CHASE_BEHIND)


def test_stretch_to_sets_the_median_distance():
    """stretch_to(records, m) gives records whose kickable median distance is m."""
    rec = synthetic(distance=4.0)
    assert median_distance(stretch_to(rec, 8.5)) == pytest.approx(8.5)
