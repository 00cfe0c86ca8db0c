"""Invariants of the duel's team game, on kicks made from synthetic records (no physics)."""

from __future__ import annotations

import numpy as np
import pytest

from kicklab.duel.game import Game, play_game, team_kicks
from kicklab.duel.kickmodel import kick_model
from kicklab.duel.params import GameParams
from kicklab.duel.records import COLUMNS, KickRecords, RecordSpec, cripple
from kicklab.duel.series import play_duel_game, play_series

SMALL = GameParams(players=5, minutes=4.0)


def synthetic(name: str = "k", distance: float = 5.0, n: int = 120) -> KickRecords:
    """Records of a straight kick: starts over the default grid, ``distance`` +- 1 m."""
    spec = RecordSpec()
    rng = np.random.default_rng(1)
    starts = np.array(spec.starts(n))
    d, a = rng.normal(distance, 1.0, n), rng.normal(0, 0.1, n)
    table = np.zeros((n, len(COLUMNS)))
    table[:, 0:2] = starts
    table[:, 2:4] = np.nan
    table[:, 4], table[:, 5] = d * np.cos(a), d * np.sin(a)
    table[:, 6] = rng.random(n) < 0.05
    table[:, 8] = 10 - 40 * np.hypot(starts[:, 0] + 0.2, starts[:, 1] - 0.05)
    return KickRecords(name, "straight", "right", spec, table)


@pytest.fixture(scope="module")
def kick():
    """The synthetic kick's game model."""
    return kick_model(synthetic(), SMALL)


def test_game_is_determined_by_its_seed(kick):
    """The same seed and teams play the same game."""
    teams = (team_kicks(5, 0, 0), team_kicks(5, 0, 0))
    a, b = play_game(3, teams, [kick], SMALL), play_game(3, teams, [kick], SMALL)
    assert (a.goals, a.kicks, a.trace) == (b.goals, b.kicks, b.trace)


def test_swapping_sides_mirrors_the_score(kick):
    """With the same kick on both teams, a pair's second game is its first mirrored."""
    for seed in range(4):
        g0 = play_duel_game(seed, 0, [kick, kick], SMALL)
        g1 = play_duel_game(seed, 1, [kick, kick], SMALL)
        assert (g0.goals_a, g0.goals_b) == (g1.goals_b, g1.goals_a)
        assert (g0.a_side, g1.a_side) == ("left", "right")


def test_kick_against_itself_is_symmetric_over_pairs(kick):
    """A kick against itself: as many goals for either team, as many games won as lost."""
    games, interrupted = play_series([kick, kick], 16, 0, SMALL, workers=1)
    assert not interrupted and len(games) == 16
    assert sum(g.goals_a for g in games) == sum(g.goals_b for g in games)
    assert sum(g.difference > 0 for g in games) == sum(g.difference < 0 for g in games)


def test_crippled_kick_scores_fewer_goals():
    """A copy of the kick that does not move the ball scores fewer goals than the kick."""
    duo = GameParams(players=2, minutes=10.0)
    live, dead = kick_model(synthetic(), duo), kick_model(cripple(synthetic(), 0.0), duo)
    games, _ = play_series([live, dead], 16, 0, duo, workers=1)
    assert sum(g.goals_a for g in games) > sum(g.goals_b for g in games)


def test_goals_only_through_the_goal_mouth():
    """Every goal crosses the goal line with the whole ball between the posts."""
    duo = GameParams(players=2, minutes=10.0)
    ys = []
    for seed in range(10):
        ys += play_game(seed, (team_kicks(2, 0, 0),) * 2, [kick_model(synthetic(), duo)],
                        duo).goal_y
    assert ys, "no goal in ten games"
    assert max(abs(y) for y in ys) < duo.goal_half - duo.ball_radius


def test_ball_rests_on_the_field(kick):
    """Between kicks the ball is on the field (out of play restarts from inside it)."""
    for seed in range(4):
        trace = np.array(play_game(seed, (team_kicks(5, 0, 0),) * 2, [kick], SMALL).trace)
        assert np.all(np.abs(trace[:, 1]) <= SMALL.field_x)
        assert np.all(np.abs(trace[:, 2]) <= SMALL.field_y)


def test_game_clock_ends_at_full_time(kick):
    """Every ball rest lies within the game's length (plus the last kick's roll)."""
    r = play_game(0, (team_kicks(5, 0, 0),) * 2, [kick], SMALL)
    assert max(t for t, _, _ in r.trace) <= SMALL.seconds + 5.0


def test_team_kicks_hand_kick_a_to_field_players_first():
    """K players use the first kick: field players in slot order, the goalkeeper last."""
    assert team_kicks(4, 0, 1, 2) == (1, 0, 0, 1)
    assert team_kicks(4, 0, 1, 4) == (0, 0, 0, 0)
    assert team_kicks(4, 0, 1, 0) == (1, 1, 1, 1)


def test_kick_chance_is_the_share_of_line_up_done():
    """An opponent arriving half-way through the line-up leaves a 1/2 chance; after it, 1."""
    assert Game.kick_chance(1.0, 2.0, 3.0) == pytest.approx(0.5)
    assert Game.kick_chance(1.0, 4.0, 3.0) == 1.0
    assert Game.kick_chance(1.0, 1.0, 3.0) == 0.0


def test_line_up_time_falls_with_the_kickable_area():
    """A larger kickable area lines up faster; the training rectangle takes align_ref_s."""
    p = GameParams()
    assert p.align_s(130.0) == pytest.approx(p.align_ref_s)
    assert p.align_s(40.0) > p.align_s(130.0) > p.align_s(400.0)


def test_timings_are_the_task_s():
    """The kick's contact and busy times are kicklab's task cycles (18 and 88 of 20 ms)."""
    from kicklab.rewards import STABLE_CYCLES
    from kicklab.scenario import KICK_CYCLES
    from kicklab.world import CYCLE

    p = GameParams()
    assert p.contact_s == pytest.approx(KICK_CYCLES * CYCLE)
    assert p.kick_busy_s == pytest.approx(STABLE_CYCLES * CYCLE)


def test_multidir_draw_uses_the_nearest_aim_cell():
    """A multi-directional kick's outcome comes from the aim cell nearest its desired aim."""
    rec = synthetic(n=40)
    rec.task = "multidir"
    rec.table[:, 2] = np.where(np.arange(40) < 20, -30.0, 30.0)
    rec.table[:, 3] = 5.0
    rec.table[:20, 4:6] = (1.0, -1.0)
    rec.table[20:, 4:6] = (1.0, 1.0)
    m = kick_model(rec, SMALL)
    rng = np.random.default_rng(0)
    assert m.draw(rng, (25.0, 6.0))[0][1] == 1.0
    assert m.draw(rng, (-20.0, 4.0))[0][1] == -1.0


def test_bad_team_sizes_and_lengths_are_refused():
    """0 or more than 11 players, or 0 minutes, is a KicklabError."""
    from kicklab.errors import KicklabError

    for kwargs in ({"players": 0}, {"players": 12}, {"minutes": 0.0}):
        with pytest.raises(KicklabError):
            GameParams(**kwargs)
