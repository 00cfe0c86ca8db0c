"""Invariants of the pool whose workers act themselves (``acting="workers"``)."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

from kicklab.errors import KicklabError
from kicklab.pool import CollectStopped, EnvPool, EnvState, PoolWorkerError
from tests.test_pool import (
    SEED,
    by_env,
    check_second_lives,
    collect_until,
    complete,
    counting_env,
    first_episodes,
    kick_env,
    policy,
    reference,
    same,
)


class Deterministic:
    """The toy policy of test_pool as a WorkerPolicy: it ignores the noise."""

    def act(self, obs, noise):
        return policy(obs)


class Noisy:
    """The toy policy plus 0.3 x the env's own noise draw; the draw is kept as an extra."""

    def act(self, obs, noise):
        actions, extras = policy(obs)
        return actions + 0.3 * noise, {**extras, "noise": noise}


class Failing:
    """A policy that raises once an episode reaches its second step."""

    def act(self, obs, noise):
        if np.any(obs[:, 1] >= 1):
            raise ValueError("boom in the policy")
        return policy(obs)


def test_workers_acting_matches_sequential_runs():
    """Acting in the workers gives every env the episodes it has run alone, across
    collect calls that cut episodes in flight."""
    n_envs = 5
    with EnvPool(counting_env, n_envs, 2, seed=SEED, acting="workers") as pool:
        got = [ep for n in (7, 1, 40, 25) for ep in pool.collect(Deterministic(), n, timeout=30)]
        got = by_env(got + collect_until(pool, Deterministic(), n_envs, 2), n_envs)
    for i in range(n_envs):
        ref = reference(i, SEED + i, len(got[i]))
        assert len(got[i]) >= 2 and all(same(ep, r) for ep, r in zip(got[i], ref)), f"env {i}"
        assert all(complete(ep) for ep in got[i])


def test_noise_belongs_to_each_env_not_to_its_worker():
    """With a noisy policy an env's episodes are the same whether its envs are spread over
    one worker or three: each env draws its noise from its own generator."""
    n_envs = 4
    runs = []
    for workers in (1, 3):
        with EnvPool(counting_env, n_envs, workers, seed=SEED, acting="workers") as pool:
            runs.append(by_env(collect_until(pool, Noisy(), n_envs, 3), n_envs))
    for i in range(n_envs):
        k = min(len(runs[0][i]), len(runs[1][i]))
        assert k >= 3 and all(same(a, b) for a, b in zip(runs[0][i][:k], runs[1][i][:k]))
        noise = np.concatenate([ep.extras["noise"] for ep in runs[0][i]])
        other = runs[0][(i + 1) % n_envs][0].extras["noise"][0]
        assert noise.std() > 0.5 and not np.allclose(noise[0], other)


def test_killed_acting_worker_is_restarted_and_training_goes_on():
    """kill -9 of a worker that acts: it restarts with fresh seeds and acts again, its
    episodes in flight are dropped and counted, and every episode returned is complete."""
    n_envs = 4
    with EnvPool(counting_env, n_envs, 2, seed=SEED, acting="workers") as pool:
        victims, first_pid = pool.groups[1], pool.worker_pids()[1]
        before = collect_until(pool, Deterministic(), n_envs, 1)
        os.kill(first_pid, signal.SIGKILL)
        after = collect_until(pool, Deterministic(), n_envs, 4)
        stats, pid = pool.stats(), pool.worker_pids()[1]
    assert pid != first_pid and stats["restarts"] == 1
    assert stats["dropped_episodes"] == len(victims)
    episodes = before + after
    assert all(complete(ep) for ep in episodes)
    check_second_lives(episodes, n_envs, victims)


def test_policy_error_reraised_with_worker_and_traceback():
    """A WorkerPolicy raising in a worker re-raises in the parent naming the worker."""
    pool = EnvPool(counting_env, 3, 2, seed=SEED, acting="workers")
    with pytest.raises(PoolWorkerError) as caught:
        pool.collect(Failing(), 100, timeout=30)
    message = str(caught.value)
    assert "pool worker" in message and "ValueError: boom in the policy" in message
    pool.close()


def test_stop_ends_collect_and_keeps_its_episodes():
    """stop() ends collect with CollectStopped; the episodes it had are returned by the next
    call, in order, and the envs still match their sequential runs."""
    calls = [0]

    def stop_after_a_while():
        calls[0] += 1
        return calls[0] > 30

    with EnvPool(counting_env, 3, 2, seed=SEED, acting="workers") as pool:
        with pytest.raises(CollectStopped):
            pool.collect(Deterministic(), 10 ** 6, timeout=30, stop=stop_after_a_while)
        held = pool.stats()["pending_steps"]
        got = pool.collect(Deterministic(), held, timeout=30)
        assert sum(map(len, got)) >= held > 0
        got += collect_until(pool, Deterministic(), 3, 2)
    for i, group in enumerate(by_env(got, 3)):
        assert all(same(ep, r) for ep, r in zip(group, reference(i, SEED + i, len(group))))


class Tagged:
    """The toy policy, each transition tagged with this policy's number."""

    def __init__(self, tag: int) -> None:
        self.tag = tag

    def act(self, obs, noise):
        actions, extras = policy(obs)
        return actions, {**extras, "tag": np.full(len(obs), self.tag)}


def test_latest_policy_reaches_the_workers_within_a_collect():
    """With ``latest`` the workers switch to a new policy in the middle of a collect: later
    transitions carry its tag, and no episode goes back to the old one; the envs' episodes
    stay their sequential runs (both policies act alike)."""
    first, second, polls = Tagged(1), Tagged(2), [0]

    def latest():
        polls[0] += 1
        return first if polls[0] < 5 else second

    with EnvPool(counting_env, 3, 2, seed=SEED, acting="workers") as pool:
        got = pool.collect(first, 400, timeout=30, latest=latest)
    tags = [ep.extras["tag"] for ep in got]
    assert tags[0][0] == 1 and tags[-1][-1] == 2
    assert all(np.all(np.diff(t) >= 0) for t in tags)
    for i, group in enumerate(by_env(got, 3)):
        for ep, r in zip(group, reference(i, SEED + i, len(group))):
            assert np.array_equal(ep.obs, r.obs) and np.array_equal(ep.actions, r.actions)


def test_acting_arguments_are_checked():
    """An unknown acting, workers acting with the lockstep twin, and a plain function given
    to a pool whose workers act are refused."""
    with pytest.raises(KicklabError, match="acting"):
        EnvPool(counting_env, 2, 1, acting="teleport")
    with pytest.raises(KicklabError, match="sync"):
        EnvPool(counting_env, 2, 1, mode="sync", acting="workers")
    with EnvPool(counting_env, 2, 2, seed=SEED, acting="workers") as pool:
        with pytest.raises(TypeError, match="WorkerPolicy"):
            pool.collect(policy, 5)
        assert all(s is EnvState.WORKER_ACTING for s in pool.states())
        assert all(complete(ep) for ep in pool.collect(Deterministic(), 5, timeout=30))


def noise_draws(hold: float) -> list[np.ndarray]:
    """Per episode, the (T, 2) standard-normal draws the workers gave a noisy policy."""
    with EnvPool(counting_env, 4, 2, seed=SEED, acting="workers", noise_hold=hold) as pool:
        episodes = collect_until(pool, Noisy(), 4, 40)
    return [ep.extras["noise"] for ep in episodes if len(ep) >= 2]


@pytest.mark.parametrize("hold", [0.0, 0.5, 1.0])
def test_held_noise_is_correlated_within_episodes_only(hold):
    """With noise_hold h each step still draws a standard normal, two steps of one episode
    are correlated h, and steps of different episodes are not correlated."""
    draws = noise_draws(hold)
    steps = np.concatenate(draws)
    within = np.array([[d[0], d[1]] for d in draws])  # first two steps of each episode
    across = np.array([[a[0], b[0]] for a, b in zip(draws, draws[1:])])
    r_within = np.corrcoef(within[:, 0].ravel(), within[:, 1].ravel())[0, 1]
    r_across = np.corrcoef(across[:, 0].ravel(), across[:, 1].ravel())[0, 1]
    assert abs(steps.std() - 1.0) < 0.1 and abs(steps.mean()) < 0.1
    assert abs(r_within - hold) < 0.15 and abs(r_across) < 0.15
    if hold == 1.0:
        assert all(np.allclose(d, d[0]) for d in draws)


def test_noise_hold_needs_workers_acting():
    """noise_hold outside [0, 1], or with the learner acting, is refused."""
    with pytest.raises(KicklabError, match="noise_hold"):
        EnvPool(counting_env, 2, 1, noise_hold=0.5)
    with pytest.raises(KicklabError, match="noise_hold"):
        EnvPool(counting_env, 2, 1, acting="workers", noise_hold=1.5)


class Zero:
    """The zero action on the real kick env (28 joints), as a WorkerPolicy."""

    def act(self, obs, noise):
        return np.zeros((len(obs), 28), np.float32), {}


def test_real_kick_env_same_first_episodes_as_the_learner_acting():
    """On the real kick env each env's first episode is the same whether the learner or the
    workers compute the (zero) actions."""
    found: dict[int, object] = {}
    with EnvPool(kick_env, 2, 2, seed=SEED, acting="workers") as pool:
        while len(found) < 2:
            for ep in pool.collect(Zero(), 1, timeout=60):
                found.setdefault(ep.env_id, ep)
    want = first_episodes("async")
    for i in range(2):
        got, ref = found[i], want[i]
        assert got.terminated and np.array_equal(got.obs, ref.obs)
        assert np.array_equal(got.rewards, ref.rewards)
        assert np.array_equal(got.final_obs, ref.final_obs)
        assert got.info["distance"] == ref.info["distance"]
