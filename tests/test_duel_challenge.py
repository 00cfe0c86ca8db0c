"""The kick challenge: attempts, targets and scores."""

from __future__ import annotations

import numpy as np
import pytest

from kicklab.duel.challenge import attempts, challenge_summary, run_challenge, score, setup
from kicklab.duel.records import RecordSpec, load_records
from kicklab.evaluation import kick_info

TINY = RecordSpec(xs=(-0.2,), ys=(0.05,), per_cell=1, directions=(0.0,), distances=(5.0,),
                  per_aim=1)


def test_attempts_run_three_to_twelve_metres_within_thirty_degrees():
    """Ten attempts put the target 3, 4, ..., 12 m away at angles within +-30 deg."""
    plan = attempts(10, seed=4)
    assert [a.distance for a in plan] == [float(d) for d in range(3, 13)]
    assert all(abs(a.angle_deg) <= 30 for a in plan)
    assert attempts(10, seed=4) == plan != attempts(10, seed=5)


def test_score_is_the_distance_from_the_target():
    """The score is the Euclidean distance of the ball's rest from the target."""
    assert score(np.array([3.0, 4.0]), np.array([0.0, 0.0])) == pytest.approx(5.0)


def test_straight_kick_faces_the_target_and_multidir_is_given_the_angle(tmp_path):
    """Straight: target at (d, 0) in the kick frame; multidir: desired (angle, clipped d)."""
    rec = load_records(kick_info("ppo"), TINY, tmp_path, 1)
    a = attempts(10)[9]  # 12 m
    sc, target = setup(a, rec)
    assert sc.direction_deg is None and target.tolist() == [12.0, 0.0]
    sc, target = setup(a, rec, (3.0, 10.0))
    assert (sc.direction_deg, sc.distance) == (a.angle_deg, 10.0)
    assert np.allclose(target, 12 * np.array([np.cos(np.radians(a.angle_deg)),
                                              np.sin(np.radians(a.angle_deg))]))


def test_played_attempt_scores_its_ball_end(tmp_path):
    """A physically played attempt's score is its ball end's distance from its target."""
    info = kick_info("ppo")
    rec = load_records(info, TINY, tmp_path, 1)
    results, interrupted = run_challenge([info], [rec], [None], 1, 0, workers=1)
    r = results[0][0]
    assert not interrupted
    assert r.score == pytest.approx(np.hypot(r.ball_x - r.target_x, r.ball_y - r.target_y))
    assert challenge_summary(results)["kicks"][0]["attempts"] == 1
