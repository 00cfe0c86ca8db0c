"""Invariants of the evaluation engine (kicklab.evaluation) and of its statistics."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from kicklab.evaluation import (
    HELD_OUT_SEED,
    EngineSettings,
    Scenario,
    evaluate,
    held_out,
    kick_info,
)
from kicklab.kickstats import summarise


@pytest.fixture(scope="module")
def keyframe_here():
    """Three held-out keyframe episodes played in this process."""
    return evaluate(kick_info("keyframe"), held_out(3), EngineSettings(workers=1))


def _outcome(r) -> tuple:
    return (r.seed, r.distance, r.direction_deg, r.fell, r.stable_cycles,
            tuple(np.round(r.ball_end, 12)), r.reward, r.invalid)


def test_results_do_not_depend_on_workers(keyframe_here):
    """The same scenarios give the same episodes on 1 worker and on 2 worker processes."""
    pooled = evaluate(kick_info("keyframe"), held_out(3), EngineSettings(workers=2))
    assert [_outcome(r) for r in pooled.results] == [_outcome(r) for r in keyframe_here.results]


def test_results_follow_the_scenarios_order(keyframe_here):
    """results[i] is the episode of scenarios[i]; nothing is interrupted."""
    assert [r.seed for r in keyframe_here.results] == [HELD_OUT_SEED + i for i in range(3)]
    assert not keyframe_here.interrupted and len(keyframe_here.played()) == 3


def test_a_fixed_start_is_used():
    """A scenario's start is where the torso is beamed relative to the ball."""
    ev = evaluate(kick_info("keyframe"), [Scenario(HELD_OUT_SEED, start=(-0.21, 0.04))],
                  EngineSettings(workers=1))
    assert np.allclose(ev.results[0].start_offset, (-0.21, 0.04))


def test_fixed_desired_direction_and_distance_are_used():
    """A multi-directional kick is asked for the scenario's desired direction and distance."""
    ev = evaluate(kick_info("ppo-multidir"),
                  [Scenario(HELD_OUT_SEED, direction_deg=-17.5, distance=6.25)],
                  EngineSettings(workers=1))
    r = ev.results[0]
    assert r.desired_direction_deg == pytest.approx(-17.5)
    assert r.desired_distance == pytest.approx(6.25)


def test_summarise_leaves_invalid_episodes_out(keyframe_here):
    """An invalid episode is counted in invalid_per_100 and left out of every other figure."""
    played = keyframe_here.played()
    bad = dataclasses.replace(played[0], distance=99.0, reward=1e6, invalid="test: blown up")
    s = summarise([bad, *played[1:]])
    rest = played[1:]
    assert (s.kicks, s.valid) == (3, 2)
    assert s.invalid_per_100 == pytest.approx(100 / 3)
    assert s.distance_mean == pytest.approx(np.mean([r.distance for r in rest]))
    assert s.distance_max < 99.0
    assert s.reward_mean == pytest.approx(np.mean([r.reward for r in rest]))
