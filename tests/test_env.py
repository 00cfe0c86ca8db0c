"""Invariants of the kick environment."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from kicklab.env import make_env
from kicklab.errors import KicklabError
from kicklab.layout import ActionMap, obs_fields
from kicklab.registry import ENV_IDS
from kicklab.rewards import total


@pytest.fixture(scope="module")
def env():
    e = make_env("naotoe", "straight")
    yield e
    e.close()


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_registered_ids_pass_checkers(env_id):
    """Every registered id passes gymnasium's and SB3's env checkers."""
    e = gym.make(env_id).unwrapped
    gym_check_env(e, skip_render_check=True)
    sb3_check_env(e, warn=False)
    e.close()


def test_sizes():
    """NAOToe: 120 observations, 28 actions; NAO: 92 and 24."""
    toe, nao = make_env("naotoe"), make_env("nao")
    assert toe.observation_space.shape == (120,) and toe.action_space.shape == (28,)
    assert nao.observation_space.shape == (92,) and nao.action_space.shape == (24,)
    f = obs_fields(toe.spec_robot)
    assert (f["legs"].start, f["ball"].start, f["force"].start, f["acc"].start,
            f["gyro"].start, f["up"].start, f["ball_angle"].start) == (21, 49, 55, 103, 109,
                                                                       115, 117)
    toe.close()
    nao.close()


def _episode(env, seed, action=None):
    obs, _ = env.reset(seed=seed)
    first = obs.copy()
    done = False
    while not done:
        a = np.zeros(env.action_space.shape) if action is None else action
        obs, reward, done, _, info = env.step(a)
    return first, reward, info


def test_same_seed_same_episode(env):
    """Resetting with the same seed replays the same episode exactly."""
    a = _episode(env, 7)
    _episode(env, 3)
    b = _episode(env, 7)
    assert np.array_equal(a[0], b[0]) and a[1] == b[1]
    assert np.array_equal(a[2]["ball_end"], b[2]["ball_end"])


def test_reward_is_sum_of_terms(env):
    """The end reward equals the weighted sum of the terms in info."""
    _, reward, info = _episode(env, 1)
    assert reward == pytest.approx(total(info["reward_terms"], env.task.reward_weights()))
    assert set(info) >= {"distance", "direction_deg", "fell", "stable_cycles", "ball_end"}


def test_observation_fields_match_percept(env):
    """Observation slices hold the named percept values (leg angles, desired inputs)."""
    obs, _ = env.reset(seed=2)
    f = env.fields
    legs = [i for i, j in enumerate(env.spec_robot.joints) if j.group == "leg"]
    n = len(legs)
    assert np.allclose(obs[f["legs"].slice][:n], env.scenario.percept.joint_angles[legs],
                       atol=1e-6)
    assert obs[f["direction"].slice][0] == 0.0 and obs[f["distance"].slice][0] == 2.0
    assert obs[f["counter"].slice][0] == 0.0


def test_trigger_right_foot_lands(env):
    """At the trigger the right foot touches the ground again."""
    env.reset(seed=4)
    assert env.scenario.right_force() > 0.0
    assert env.scenario.trigger_cycle >= env.scenario.params.step_cycles


@pytest.mark.parametrize("mode", ["centered", "linear"])
def test_action_map_round_trip(env, mode):
    """encode(decode(a)) == a and the centered map's zero action is the start pose."""
    amap = ActionMap(env.spec_robot, env.scenario.stand, mode)
    rng = np.random.default_rng(0)
    a = rng.uniform(-1, 1, amap.size).astype(np.float32)
    angles, speeds = amap.decode(a)
    assert np.allclose(amap.encode(angles, speeds), a, atol=1e-5)
    if mode == "centered":
        zero_angles, _ = amap.decode(np.zeros(amap.size))
        assert np.allclose(zero_angles, amap.start)


def test_multidir_samples_inputs():
    """The multi-directional task samples direction and distance within the given ranges."""
    e = make_env("naotoe", "multidir", directions=(-10, 10), distances=(4, 5))
    for seed in range(3):
        _, info = e.reset(seed=seed)
        assert -10 <= info["desired_direction_deg"] <= 10
        assert 4 <= info["desired_distance"] <= 5
    e.close()


def test_unknown_names_list_valid_ones():
    """Unknown robot or task names raise a KicklabError naming the valid ones."""
    with pytest.raises(KicklabError, match="naotoe"):
        make_env("robby")
    with pytest.raises(KicklabError, match="multidir"):
        make_env("naotoe", "curl")
