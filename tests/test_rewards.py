"""Reward terms: pure functions and the fall-credit option."""

import numpy as np
import pytest

from kicklab.env import make_env
from kicklab.rewards import credit_on_fall, fall_term, straight_terms, total


def test_fall_term_bounds():
    """The fall term is 0 for 88 stable cycles and -1 for none."""
    assert fall_term(88) == 0.0 and fall_term(0) == -1.0


def test_credit_on_fall_scales_all_but_fall():
    """With credit c, a fall keeps c of the distance terms and all of the fall term."""
    terms = straight_terms((4.0, -1.0), 30)
    scaled = credit_on_fall(terms, True, 0.0)
    assert scaled == {"forward": 0.0, "lateral": -0.0, "fall": terms["fall"]}
    assert credit_on_fall(terms, False, 0.0) == terms


def test_env_no_credit_for_falling_kick():
    """An env with fall_credit 0 pays only the fall term for a kick that falls."""
    env = make_env("naotoe", "straight", fall_credit=0.0)
    env.reset(seed=3)
    done, k = False, 0
    while not done:  # a wild alternating action tips the robot over
        obs, reward, done, _, info = env.step(np.full(env.action_space.shape, (-1) ** k))
        k += 1
    env.close()
    assert info["fell"]
    assert info["reward_terms"]["forward"] == 0.0
    assert reward == total(info["reward_terms"], {"forward": 1, "lateral": 1, "fall": 1})


def test_multidir_oracle_bound():
    """The multidir oracle: a kick reaching every desired distance scores 100, a fall scores
    only its fall term, and a kick must reach 4.70 m every time for a mean reward of 75."""
    from kicklab.bounds import needed_distance, oracle_reward

    desired = np.linspace(3.0, 10.0, 71)
    far = oracle_reward(np.array([12.0]), np.array([88]), np.array([False]), desired)
    fallen = oracle_reward(np.array([12.0]), np.array([44]), np.array([True]), desired)
    short = oracle_reward(np.array([3.0]), np.array([88]), np.array([False]), desired)
    assert far == pytest.approx(100.0)
    assert fallen == pytest.approx(-12.5)
    assert short == pytest.approx(100.0 * np.mean(3.0 / desired))
    assert needed_distance() == pytest.approx(4.70, abs=0.01)


def test_as_kicked_score_matches_the_reward_and_never_beats_the_oracle():
    """A kick landing on the one target scores 100 there; as kicked never beats the oracle."""
    from kicklab.bounds import as_kicked_reward, oracle_reward

    on_target = as_kicked_reward(np.array([[5.0, 0.0]]), np.array([88]), np.array([False]),
                                 np.array([0.0]), np.array([5.0]))
    assert on_target == pytest.approx(100.0)
    rng = np.random.default_rng(3)
    ends = np.column_stack([rng.uniform(1, 6, 50), rng.uniform(-1, 1, 50)])
    stable, fell = np.full(50, 88), np.zeros(50, dtype=bool)
    desired, dirs = np.linspace(3, 10, 15), np.linspace(-30, 30, 13)
    kicked = as_kicked_reward(ends, stable, fell, dirs, desired)
    bound = oracle_reward(np.hypot(ends[:, 0], ends[:, 1]), stable, fell, desired)
    assert kicked < bound


def test_distance_only_score_lies_between_as_kicked_and_the_oracle():
    """Cutting each kick to the best length in its own direction scores at least as kicked
    and at most the oracle; a straight 10 m kick against 30 deg targets scores 100 (1 - sin 30)."""
    from kicklab.bounds import as_kicked_reward, distance_only_reward, oracle_reward

    one = distance_only_reward(np.array([10.0]), np.array([0.0]), np.array([88]),
                               np.array([False]), np.array([30.0]), np.array([5.0]))
    assert one == pytest.approx(50.0)
    rng = np.random.default_rng(4)
    dist, kicked = rng.uniform(1, 6, 50), rng.uniform(-10, 10, 50)
    ends = np.column_stack([dist * np.cos(np.radians(kicked)), dist * np.sin(np.radians(kicked))])
    stable, fell = np.full(50, 88), rng.uniform(size=50) < 0.1
    desired, dirs = np.linspace(3, 10, 15), np.linspace(-30, 30, 13)
    follows = distance_only_reward(dist, kicked, stable, fell, dirs, desired)
    assert as_kicked_reward(ends, stable, fell, dirs, desired) <= follows + 1e-9
    assert follows < oracle_reward(dist, stable, fell, desired)
    turned = [distance_only_reward(dist, kicked, stable, fell, dirs, desired, a)
              for a in (10.0, 90.0)]
    assert follows <= turned[0] <= turned[1]
    assert turned[1] == pytest.approx(oracle_reward(dist, stable, fell, desired))
