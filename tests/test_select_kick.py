"""benchmarks.select_kick: the pick among checkpoint kicks."""

from __future__ import annotations

from benchmarks.select_kick import pick


def _s(reward: float, falls: float) -> dict:
    return {"reward": reward, "falls": falls}


def test_pick_is_the_best_reward_within_the_falls_bound():
    """The pick is the highest mean reward among the kicks whose falls are within the bound."""
    scores = [_s(3.9, 8.3), _s(3.4, 6.3), _s(4.1, 1.0), _s(3.8, 3.3)]
    assert pick(scores, 7.0) == 2
    assert pick(scores, 10.0) == 2
    assert pick([_s(5.0, 9.0), _s(3.0, 2.0)], 7.0) == 1


def test_no_pick_when_every_kick_falls_too_often():
    """No kick within the bound gives no pick."""
    assert pick([_s(4.0, 9.0), _s(4.5, 12.0)], 7.0) is None


def test_a_kick_exactly_at_the_bound_is_within_it():
    """21 falls in 300 kicks (7%, 7.000000000000001 in floating point) is within a 7% bound."""
    assert pick([_s(1.9, 100 * 21 / 300), _s(1.8, 9.7)], 7.0) == 0
