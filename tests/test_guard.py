"""Invariants of the physics guard: unphysical cycles make an episode invalid and unpaid."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kicklab.env import make_env
from kicklab.guard import IMPACT_GAIN, PhysicsGuard, max_ball_speed, max_striking_speed
from kicklab.kicks import load_kick
from kicklab.rewards import total
from kicklab.robot import get_robot

SPEC = get_robot("naotoe")


def _rest() -> np.ndarray:
    return np.zeros(len(SPEC.joints))


def test_a_physical_cycle_passes_and_each_glitch_is_named():
    """Rest passes; a NaN, a joint 9 deg past its stop, a 40 deg jump and a ball faster than
    the bound are each caught, with the joint or the speed named."""
    nan = _rest()
    nan[3] = math.nan
    knee = _rest()
    knee[SPEC.joints.index(SPEC.joint("rle4"))] = math.radians(1.0 + 9.0)
    jump = _rest()
    jump[SPEC.joints.index(SPEC.joint("rle7"))] = math.radians(40.0)
    for angles, ball, needle in ((nan, (0, 0, 0), "NaN"), (knee, (0, 0, 0), "rlj4 at 10.0"),
                                 (jump, (0, 0, 0), "rlj7 jumped 40.0"),
                                 (_rest(), (20.0, 0, 0), "ball at 20.0 m/s")):
        guard = PhysicsGuard(SPEC)
        guard.check(_rest(), (0.0, 0.0, 0.0))
        assert guard.reason is None
        guard.check(angles, ball)
        assert guard.reason is not None and needle in guard.reason, guard.reason
    guard.clear()
    assert guard.reason is None and guard.cycles == 0


def test_the_first_reason_is_kept():
    """Once invalid, later cycles do not overwrite the reason."""
    guard = PhysicsGuard(SPEC)
    guard.check(_rest(), (20.0, 0.0, 0.0))
    first = guard.reason
    guard.check(_rest(), (30.0, 0.0, 0.0))
    assert guard.reason == first and "cycle 1" in first


def test_ball_bound_exceeds_what_the_keyframe_kicks_striking_foot_reaches():
    """The ball bound is IMPACT_GAIN x a striking-speed bound that the right toe of the
    hand-made kick stays under on real episodes."""
    env = make_env("naotoe", "straight")
    kick = load_kick("keyframe", "naotoe")
    toe = env.world.link_index["rtoe"]
    peak = 0.0
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        kick.reset(env.actions)
        done, cycle = False, 0
        while not done:
            obs, _, done, _, _ = env.step(kick.act(obs, cycle))
            v = env.world.client.getLinkState(env.world.robot, toe, computeLinkVelocity=1)[6]
            peak, cycle = max(peak, float(np.linalg.norm(v))), cycle + 1
    env.close()
    assert 1.0 < peak < max_striking_speed(SPEC)
    assert max_ball_speed(SPEC) == pytest.approx(IMPACT_GAIN * max_striking_speed(SPEC))


def test_a_glitch_in_the_kick_makes_the_episode_invalid_and_unpaid():
    """A knee forced 60 deg past its stop in the middle of a kick: the episode ends with
    info["invalid"] naming it, every reward term 0, and reward = the weighted sum of terms."""
    env = make_env("naotoe", "straight")
    obs, _ = env.reset(seed=3)
    zero = np.zeros(env.action_space.shape, np.float32)
    env.step(zero)
    knee = env.world.joint_ids[SPEC.joints.index(SPEC.joint("rle4"))]
    env.world.client.resetJointState(env.world.robot, knee, math.radians(61.0), 0.0)
    done, info, reward = False, {}, None
    while not done:
        obs, reward, done, _, info = env.step(zero)
    env.close()
    assert info["invalid"] is not None and "rlj4" in info["invalid"]
    assert all(v == 0.0 for v in info["reward_terms"].values()) and reward == 0.0
    assert reward == total(info["reward_terms"], env.task.reward_weights())


def test_a_plain_episode_is_valid():
    """The hand-made kick's episodes pass the guard (info["invalid"] is None)."""
    env = make_env("naotoe", "straight")
    kick = load_kick("keyframe", "naotoe")
    from kicklab.episodes import run_episode

    results = [run_episode(env, kick, seed) for seed in range(3)]
    env.close()
    assert all(r.invalid is None for r in results)


@pytest.mark.parametrize("strike_before, strike_now, ball, caught", [
    (1.0, 0.5, 5.0, True),    # 5 m/s from a 1 m/s strike: energy from nowhere
    (0.0, 0.0, 8.0, True),    # a ball pushed out of a squeeze, nothing near it moving
    (3.0, 2.0, 5.2, False),   # within 1.8 x 3 m/s plus the sampling slack
    (0.0, 3.0, 5.9, False),   # the strike sampled at the end of the cycle counts too
    (0.0, 0.0, 0.4, False),   # gains under 0.5 m/s in a cycle are not strikes (gravity)
])
def test_a_ball_faster_than_its_strike_is_caught(strike_before, strike_now, ball, caught):
    """A ball that speeds up in a cycle to more than IMPACT_GAIN x the striking point's
    speed (at this cycle's end or the last's) plus the slack marks the episode invalid."""
    guard = PhysicsGuard(SPEC)
    guard.check(_rest(), (0.0, 0.0, 0.0), strike_before)
    guard.check(_rest(), (ball, 0.0, 0.0), strike_now)
    assert (guard.reason is not None) == caught, guard.reason
    if caught:
        assert "struck at" in guard.reason


def test_the_impact_rule_needs_a_sampled_strike():
    """Without a striking speed (None) only the absolute ball bound applies."""
    guard = PhysicsGuard(SPEC)
    guard.check(_rest(), (0.0, 0.0, 0.0))
    guard.check(_rest(), (8.0, 0.0, 0.0))
    assert guard.reason is None


def test_the_world_samples_the_striking_speed():
    """A world's striking speed is positive once a kick's swing foot meets the ball."""
    env = make_env("naotoe", "straight")
    try:
        world = env.unwrapped.world
        obs, _ = env.reset(seed=3)
        kick = load_kick("keyframe", "naotoe")
        kick.reset(env.unwrapped.actions)
        seen, done, cycle = [], False, 0
        while not done:
            obs, _, done, _, _ = env.step(kick.act(obs, cycle))
            seen.append(world.striking_speed())
            cycle += 1
        assert max(seen) > 0.5
    finally:
        env.close()
