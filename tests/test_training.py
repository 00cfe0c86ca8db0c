"""Training internals: the normaliser, per-episode rollout buffers, cloning a keyframe kick."""

from __future__ import annotations

import functools
import os
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

from kicklab import training
from kicklab.env import make_env
from kicklab.errors import KicklabError
from kicklab.imitation import clone_into
from kicklab.kicks import load_kick
from kicklab.pool import EnvPool, Episode
from kicklab.profile import load_profile
from kicklab.runs import RunFolder
from kicklab.training import MIN_VAR, Normaliser, build_model, episodes_to_buffer


@pytest.fixture(scope="module")
def env():
    """A NAOToe straight-kick env."""
    e = make_env("naotoe", "straight")
    yield e
    e.close()


def _episode(env_id: int, length: int, reward: float, obs_dim: int, act_dim: int) -> Episode:
    rng = np.random.default_rng(length)
    obs = rng.normal(size=(length, obs_dim)).astype(np.float32)
    rewards = np.zeros(length, np.float32)
    rewards[-1] = reward
    return Episode(env_id, obs, rng.normal(size=(length, act_dim)).astype(np.float32), rewards,
                   {"nobs": obs, "log_prob": np.zeros(length, np.float32)}, obs[-1], True,
                   False, {})


def test_normaliser_floors_the_variance():
    """A dimension that never moved is scaled by at most 1/sqrt(MIN_VAR), not by 1/1e-4."""
    norm = Normaliser(2, True)
    norm.rms.update(np.array([[1.0, 0.0], [1.0, 2.0], [1.0, 4.0]]))
    z = norm(np.array([[1.001, 2.0]]))
    assert z[0, 0] == pytest.approx((1.001 - norm.rms.mean[0]) / np.sqrt(MIN_VAR), rel=1e-3)
    assert abs(z[0, 0]) < 0.2
    assert np.all(norm.stats()[1] >= MIN_VAR)


def test_advantages_do_not_cross_episodes(env):
    """GAE runs per episode: an episode's returns ignore the rewards of the next one."""
    p = load_profile("quick").with_overrides(gamma=1.0, gae_lambda=1.0)
    model = build_model(p, env.observation_space, env.action_space, 0)
    n, a = env.observation_space.shape[0], env.action_space.shape[0]
    episodes = [_episode(0, 3, 1.0, n, a), _episode(1, 4, 10.0, n, a)]
    buf = episodes_to_buffer(model, episodes)
    assert buf.buffer_size == 7
    np.testing.assert_allclose(buf.returns[:3, 0], 1.0, rtol=1e-5)
    np.testing.assert_allclose(buf.returns[3:, 0], 10.0, rtol=1e-5)
    assert list(buf.episode_starts[:, 0]) == [1, 0, 0, 1, 0, 0, 0]


def test_cloned_keyframe_acts_like_the_kick_on_new_seeds(env):
    """After behaviour cloning, the policy's mean action follows the keyframe kick on
    seeds it was not cloned on."""
    torch.manual_seed(0)
    p = load_profile("straight")
    model = build_model(p, env.observation_space, env.action_space, 0)
    norm = Normaliser(env.observation_space.shape[0], True)
    kick = load_kick("keyframe", "naotoe")
    report = clone_into(model, norm, kick, p.env_kwargs(), episodes=24, epochs=60)
    assert report.action_mse < 5e-3
    errors = []
    for seed in (777, 778):
        obs, _ = env.reset(seed=seed)
        kick.reset(env.actions)
        done, cycle = False, 0
        while not done:
            with torch.no_grad():
                a = model.policy(torch.as_tensor(norm(obs[None])), deterministic=True)[0]
            target = kick.act(obs, cycle)
            errors.append(float(np.median(np.abs(a.numpy()[0] - target))))
            obs, _, done, _, _ = env.step(target)
            cycle += 1
    assert np.median(errors) < 0.05


def test_atomic_write_has_the_usual_file_mode(tmp_path):
    """An atomically written file gets the mode a plain open() would give (umask applied)."""
    import os

    from kicklab import atomic

    atomic.write_text(tmp_path / "a.txt", "x")
    (tmp_path / "b.txt").write_text("x")
    assert os.stat(tmp_path / "a.txt").st_mode == os.stat(tmp_path / "b.txt").st_mode


@pytest.mark.parametrize(("overlap", "acting"),
                         [(True, "learner"), (True, "workers"), (False, "learner"),
                          (False, "workers")])
def test_train_run_counts_real_transitions(tmp_path, overlap, acting):
    """With and without collecting during the update, acting in the learner or in the workers,
    steps are the rollouts' real transitions and every rollout holds at least n_steps * envs
    of them."""
    from kicklab.runs import RunFolder
    from kicklab.training import train_run

    p = load_profile("quick").with_overrides(steps=300, collect_during_update=overlap,
                                             acting=acting)
    run = RunFolder.create(tmp_path, "r", p, "test")
    result = train_run(run)
    rows = run.metrics()
    assert not result.interrupted and rows[-1]["steps"] >= 300
    assert rows[-1]["steps"] == sum(r["rollout_steps"] for r in rows)
    assert all(r["rollout_steps"] >= p.rollout_steps for r in rows)
    assert all(np.isfinite(r["behaviour_kl"]) for r in rows)


def test_straight_kick_opened_for_multidir_ignores_the_task_inputs(env):
    """After open_task_inputs the policy's mean action and value do not depend on the desired
    direction and distance, and the normaliser holds the multidir ranges for them."""
    import math

    from kicklab.warmstart import open_task_inputs

    p = load_profile("multidir")
    model = build_model(p, env.observation_space, env.action_space, 0)
    norm = Normaliser(env.observation_space.shape[0], True)
    open_task_inputs(model, norm, p)
    obs, _ = env.reset(seed=3)
    batch = np.repeat(obs[None], 2, axis=0)
    batch[1, -2:] = (math.radians(40.0), 0.9)  # another desired direction and distance
    with torch.no_grad():
        x = torch.as_tensor(norm(batch))
        actions = model.policy(x, deterministic=True)[0].numpy()
        values = model.policy.predict_values(x).numpy()
    np.testing.assert_allclose(actions[0], actions[1], atol=1e-6)
    np.testing.assert_allclose(values[0], values[1], atol=1e-6)
    assert norm.rms.mean[-2] == pytest.approx(0.0)
    assert norm.rms.var[-2] == pytest.approx(math.radians(90.0) ** 2 / 12)
    assert norm.rms.mean[-1] == pytest.approx(0.65)


def test_each_update_times_its_collection_and_update(tmp_path):
    """Every metrics row holds the rollout's collection time and the update's time, both
    positive and together within the wall time between updates."""
    from kicklab.runs import RunFolder
    from kicklab.training import train_run

    p = load_profile("quick").with_overrides(steps=300)
    run = RunFolder.create(tmp_path, "r", p, "test")
    train_run(run)
    rows = run.metrics()
    walls = [0.0] + [r["wall_s"] for r in rows]
    for r, before in zip(rows, walls):
        assert r["collect_s"] > 0 and r["update_s"] > 0
        assert r["collect_s"] + r["update_s"] <= r["wall_s"] - before + 0.05


def test_metrics_of_an_older_run_gain_the_new_columns(tmp_path):
    """Appending a row with columns an older metrics.csv lacks keeps the old rows' values and
    leaves their new cells blank (read as NaN)."""
    import math

    from kicklab.runs import RunFolder
    from kicklab.training import UpdateStats

    run = RunFolder.create(tmp_path, "r", load_profile("quick"), "test")
    old = UpdateStats(1, 100, 5, 2.0, 2.5, 0.5, 1.0, 0.0, 100, 0, 0).row()
    del old["collect_s"], old["update_s"]
    header = ",".join(old) + "\n"
    (run.path / "metrics.csv").write_text(header + ",".join(str(v) for v in old.values()) + "\n")
    run.append_metrics(UpdateStats(2, 200, 9, 4.0, 2.2, 0.7, 1.5, 0.0, 100, 0, 0,
                                   collect_s=1.5, update_s=0.4))
    rows = run.metrics()
    assert [r["update"] for r in rows] == [1, 2] and rows[0]["mean_distance"] == 1.0
    assert math.isnan(rows[0]["collect_s"]) and rows[1]["collect_s"] == 1.5
    assert rows[1]["update_s"] == 0.4


def test_policy_snapshot_acts_like_the_learners_actor(env):
    """The numpy snapshot a worker runs gives the learner-side Actor's actions and
    log-probabilities for the same noise, and survives pickling unchanged."""
    import pickle

    from kicklab.training import Actor, PolicySnapshot

    p = load_profile("quick")
    model = build_model(p, env.observation_space, env.action_space, 0)
    norm = Normaliser(env.observation_space.shape[0], True)
    obs = np.stack([env.reset(seed=s)[0] for s in (1, 2, 3)])
    norm.rms.update(obs)
    actor = Actor(model, norm, lambda: False)
    torch.manual_seed(5)
    want, want_extras = actor(obs)
    torch.manual_seed(5)
    noise = torch.randn((3, env.action_space.shape[0]), dtype=torch.float64).numpy()
    snapshot = pickle.loads(pickle.dumps(PolicySnapshot.of(model, norm)))
    got, extras = snapshot.act(obs, noise)
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(extras["log_prob"], want_extras["log_prob"])
    np.testing.assert_array_equal(extras["nobs"], want_extras["nobs"])


def _on_policy_buffer(env, seed: int):
    """A model and a buffer of 64 transitions whose actions and log-probs are its own."""
    model = build_model(load_profile("quick"), env.observation_space, env.action_space, seed)
    obs = np.random.default_rng(seed).normal(size=(64, env.observation_space.shape[0]))
    obs = torch.as_tensor(obs, dtype=torch.float32)
    with torch.no_grad():
        actions, _, log_prob = model.policy(obs)
    ep = Episode(0, obs.numpy(), actions.numpy(), np.ones(64, np.float32),
                 {"nobs": obs.numpy(), "log_prob": log_prob.numpy()}, obs[-1].numpy(), True,
                 False, {})
    return model, episodes_to_buffer(model, [ep])


def test_behaviour_log_ratio_is_zero_for_the_policys_own_rollout(env):
    """A rollout the current policy collected has log pi_behaviour - log pi_current = 0."""
    from kicklab.training import behaviour_log_ratio

    model, buf = _on_policy_buffer(env, 1)
    assert np.abs(behaviour_log_ratio(model, buf)).max() < 1e-4


def test_decoupling_centres_ppo_on_the_current_policy_and_weights_advantages(env):
    """After the policy moved, decouple_behaviour makes the buffer's log-probs the current
    policy's and multiplies each advantage by min(pi_current / pi_behaviour, cap); the
    value targets stay."""
    from kicklab.training import MAX_BEHAVIOUR_WEIGHT, behaviour_log_ratio, decouple_behaviour

    model, buf = _on_policy_buffer(env, 2)
    with torch.no_grad():
        model.policy.log_std += 0.3
        model.policy.action_net.bias += 0.05
    advantages, returns = buf.advantages.copy(), buf.returns.copy()
    log_ratio = behaviour_log_ratio(model, buf)
    assert np.abs(log_ratio).min() > 1e-3
    decouple_behaviour(buf, log_ratio)
    assert np.abs(behaviour_log_ratio(model, buf)).max() < 1e-4
    weight = np.minimum(np.exp(-log_ratio), MAX_BEHAVIOUR_WEIGHT)
    np.testing.assert_allclose(buf.advantages[:, 0], advantages[:, 0] * weight, rtol=1e-5)
    np.testing.assert_array_equal(buf.returns, returns)


class _Breaking(gym.Wrapper):
    """A kick env that breaks at its ``at``-th step: raises, or (``die``) ends its worker
    process at once (exit code 3) if the file ``marker`` still holds a count > 0."""

    def __init__(self, env, at: int, die: bool, marker: str | None) -> None:
        super().__init__(env)
        self.at, self.die, self.marker, self.steps = at, die, marker, 0

    def step(self, action):
        self.steps += 1
        if self.steps == self.at:
            if not self.die:
                raise RuntimeError("env broke")
            path = Path(self.marker)
            left = int(path.read_text())
            if left > 0:
                path.write_text(str(left - 1))
                os._exit(3)
        return self.env.step(action)


def breaking_env(env_kwargs: dict, at: int, die: bool, marker: str | None, env_id: int):
    """Pool env ``env_id``: a kick env that breaks at its ``at``-th step (``_Breaking``)."""
    return _Breaking(make_env(**env_kwargs), at, die, marker)


def _run_with_breaking_pool(tmp_path, monkeypatch, at: int, die: bool, marker=None):
    """A quick run whose pool's envs break at step ``at``; the run folder."""
    profile = load_profile("quick").with_overrides(steps=768)
    run = RunFolder.create(tmp_path, "b", profile, "kicklab train --name b")

    def breaking_pool(profile, seed, mode="async", on_event=None):
        env_fn = functools.partial(breaking_env, profile.env_kwargs(), at, die, marker)
        return EnvPool(env_fn, profile.envs, profile.workers, seed=seed, acting=profile.acting,
                       on_event=on_event)

    monkeypatch.setattr(training, "open_pool", breaking_pool)
    return run


def test_pool_that_cannot_go_on_saves_and_ends_with_one_error(tmp_path, monkeypatch):
    """An env that raises mid-run ends training with the checkpoint and the kick saved, the
    reason and the worker's traceback in train.log, and a one-line KicklabError."""
    run = _run_with_breaking_pool(tmp_path, monkeypatch, at=300, die=False)
    with pytest.raises(KicklabError, match=r"training stopped at update \d+: pool worker \d "
                       r"failed in env \d; checkpoint and kick saved") as caught:
        training.train_run(run)
    assert "\n" not in str(caught.value) and "--resume" in str(caught.value)
    assert run.latest_checkpoint().update >= 1
    assert load_kick(str(run.kick_path), "naotoe").robot == "naotoe"
    log = (run.path / "train.log").read_text()
    assert "the env pool cannot go on" in log and "RuntimeError: env broke" in log


def test_worker_restarts_are_logged_with_their_cause(tmp_path, monkeypatch):
    """A worker process that dies mid-run is restarted; train.log says which, why, and that
    it came back, and training finishes its budget."""
    marker = tmp_path / "deaths"
    marker.write_text("1")
    run = _run_with_breaking_pool(tmp_path, monkeypatch, at=40, die=True, marker=str(marker))
    result = training.train_run(run)
    log = (run.path / "train.log").read_text()
    assert not result.interrupted and result.stats.steps >= 768
    assert "died (exit code 3); restarting it" in log and "restarted (restart 1" in log


def test_curve_time_and_step_axes_read_in_the_runs_own_units():
    """curve.png's axes use seconds / minutes / hours and steps / thousands / millions by the
    run's length, so a short run's ticks are not all 0.00."""
    from kicklab.plots import STEP_UNITS, TIME_UNITS, scaled_axis

    assert scaled_axis([3.0, 90.0], TIME_UNITS) == ([3.0, 90.0], "wall time (s)")
    assert scaled_axis([60.0, 1800.0], TIME_UNITS) == ([1.0, 30.0], "wall time (min)")
    assert scaled_axis([3600.0, 18000.0], TIME_UNITS)[1] == "wall time (h)"
    assert scaled_axis([128.0, 512.0], STEP_UNITS) == ([128.0, 512.0], "steps")
    assert scaled_axis([5e4, 1.5e6], STEP_UNITS)[1] == "steps (thousands)"
    assert scaled_axis([2e7], STEP_UNITS) == ([20.0], "steps (millions)")
