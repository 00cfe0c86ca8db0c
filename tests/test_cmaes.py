"""CMA-ES training's parts: the generations' starts, candidate scores, the rebuilt search."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kicklab.cmaes import (
    Search,
    bank_uses,
    candidate_score,
    env_kwargs,
    generation_scenarios,
)
from kicklab.errors import KicklabError
from kicklab.evaluation import MONITOR_SEED, no_trigger_result
from kicklab.profile import load_profile

PROFILE = load_profile("genetic")


def _sphere(xs) -> list[float]:
    return [-float(np.sum((np.asarray(x) - 0.3) ** 2)) for x in xs]


def test_each_start_of_a_generation_is_a_walk_in_of_its_own():
    """A generation's seeds name distinct saved walk-ins, a new set each generation, all
    below the monitoring band."""
    uses = bank_uses(PROFILE)
    seen = set()
    for g in range(50):
        keys = {s.seed // uses for s in generation_scenarios(PROFILE, g)}
        assert len(keys) == PROFILE.cma_episodes and not keys & seen
        seen |= keys
    big = PROFILE.with_overrides(seed=799)
    assert max(s.seed for s in generation_scenarios(big, 10_000)) < MONITOR_SEED


def test_one_saved_walk_in_serves_every_candidate_and_the_centre():
    """The env's start-state bank keeps a walk-in for popsize + 1 plays."""
    assert env_kwargs(PROFILE)["start_state_uses"] == PROFILE.popsize + 1
    assert "robot" not in env_kwargs(PROFILE) and "task" not in env_kwargs(PROFILE)


def test_a_start_without_a_trigger_scores_nothing_for_the_candidate():
    """Episodes whose walk-in never triggered are left out of a candidate's mean."""
    from kicklab.evaluation import Scenario

    class R:
        def __init__(self, reward):
            self.reward = reward

    assert candidate_score([R(1.0), R(3.0), no_trigger_result(Scenario(1))]) == 2.0
    assert candidate_score([no_trigger_result(Scenario(1))]) < -100


def test_cmaes_climbs_a_simple_hill():
    """On a smooth function the search's centre gets closer to the top."""
    s = Search(np.full(6, 0.8), PROFILE.with_overrides(popsize=8, sigma0=0.2))
    start = _sphere([s.centre])[0]
    for _ in range(40):
        s.tell(_sphere(s.ask()))
    assert _sphere([s.centre])[0] > start / 10


def test_a_rebuilt_search_asks_what_the_saved_one_would():
    """Telling a fresh search the saved scores again gives the saved state exactly."""
    p = PROFILE.with_overrides(popsize=5)
    a = Search(np.full(4, 0.5), p)
    for _ in range(7):
        a.tell(_sphere(a.ask()))
    state = {"x0": a.x0, "scores": np.array(a.history), "last_xs": np.array(a.last_xs),
             "best_x": a.best_x, "meta": {}}
    b = Search(np.full(4, 0.5), p)
    b.replay(state)
    assert np.array_equal(np.array(a.ask()), np.array(b.ask()))
    assert math.isclose(a.sigma, b.sigma)


def test_a_changed_start_cannot_be_resumed():
    """A checkpoint of another start vector is refused."""
    s = Search(np.full(4, 0.5), PROFILE)
    with pytest.raises(KicklabError, match="start kick"):
        s.replay({"x0": np.full(4, 0.4), "scores": np.zeros((0, 16)), "last_xs": np.zeros(0),
                  "best_x": np.zeros(4), "meta": {}})
