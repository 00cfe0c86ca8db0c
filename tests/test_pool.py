"""Invariants of the env pool, checked against its sequential and lockstep twins."""

from __future__ import annotations

import functools
import os
import signal
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from kicklab.errors import KicklabError
from kicklab.pool import (
    MAX_RESTART_TRIES,
    RESTART_SEED_STRIDE,
    EnvPool,
    EnvState,
    Episode,
    PoolWorkerError,
    split_envs,
)

SEED = 11


class CountingEnv(gym.Env):
    """Deterministic toy env: obs = [env_id, t, length, x]; the length (2..7) and the
    start of x are drawn at reset; x moves by the sum of the action. Odd lengths end
    truncated, even ones terminated. ``fail_at`` makes it raise in make/reset/step."""

    def __init__(self, env_id: int, fail_at: str | None = None, delay: float = 0.0) -> None:
        if fail_at == "make":
            raise ValueError(f"boom in make of env {env_id}")
        self.env_id, self.fail_at, self.delay = env_id, fail_at, delay
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (4,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.t, self.length, self.x = 0, 0, 0.0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if self.fail_at == "reset":
            raise ValueError("boom in reset")
        self.t, self.length = 0, int(self.np_random.integers(2, 8))
        self.x = float(self.np_random.uniform(-1.0, 1.0))
        return self._obs(), {}

    def step(self, action):
        if self.fail_at == "step" and self.t == 1:
            raise ValueError("boom in step")
        if not self.action_space.contains(np.asarray(action, np.float32)):
            raise ValueError(f"unclipped action {action}")
        time.sleep(self.delay)
        self.x += float(np.sum(action))
        self.t += 1
        done = self.t >= self.length
        info = {"t": self.t, "x": self.x} if done else {}
        return self._obs(), self.x - 0.1 * self.t, done and self.length % 2 == 0, \
            done and self.length % 2 == 1, info

    def _obs(self) -> np.ndarray:
        return np.array([self.env_id, self.t, self.length, self.x], np.float32)


def dying_env(env_id: int, marker: str) -> CountingEnv:
    """Env ``env_id``, unless the file ``marker`` holds a count n > 0: then it writes n - 1
    there and its process dies at once (exit code 3), as a worker that dies while it is
    being built."""
    path = Path(marker)
    left = int(path.read_text()) if path.exists() else 0
    if left > 0:
        path.write_text(str(left - 1))
        os._exit(3)
    return counting_env(env_id)


def counting_env(env_id: int, fail_env: int = -1, fail_at: str | None = None,
                 delay: float = 0.0) -> CountingEnv:
    """Env ``env_id``; env ``fail_env`` fails at ``fail_at``; odd envs sleep ``delay``."""
    return CountingEnv(env_id, fail_at if env_id == fail_env else None,
                       delay * (env_id % 2))


def policy(obs: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Deterministic, row by row; actions reach beyond the action bounds on purpose."""
    actions = 1.5 * np.tanh(np.stack([obs[:, 3] + 0.3 * obs[:, 1], -0.5 * obs[:, 3]], 1))
    return actions, {"value": 2.0 * obs[:, 3], "log_prob": -obs[:, 1]}


def reference(env_id: int, seed: int, n: int) -> list[Episode]:
    """The first ``n`` episodes of env ``env_id`` run in this process, one at a time."""
    env, episodes = counting_env(env_id), []
    obs, _ = env.reset(seed=seed)
    while len(episodes) < n:
        rows, done = [], False
        while not done:
            action, extras = policy(obs[None])
            new, reward, terminated, truncated, info = env.step(np.clip(action[0], -1, 1))
            rows.append((obs, action[0], reward, {k: v[0] for k, v in extras.items()}))
            obs, done = new, terminated or truncated
        episodes.append(Episode(env_id, np.stack([r[0] for r in rows]),
                                np.stack([r[1] for r in rows]), np.array([r[2] for r in rows]),
                                {k: np.stack([r[3][k] for r in rows]) for k in rows[0][3]},
                                obs, terminated, truncated, info))
        obs, _ = env.reset()
    return episodes


def same(a: Episode, b: Episode) -> bool:
    """Two episodes are equal field by field."""
    return (a.env_id == b.env_id and np.array_equal(a.obs, b.obs)
            and np.array_equal(a.actions, b.actions) and np.array_equal(a.rewards, b.rewards)
            and a.extras.keys() == b.extras.keys()
            and all(np.array_equal(a.extras[k], b.extras[k]) for k in a.extras)
            and np.array_equal(a.final_obs, b.final_obs) and a.terminated == b.terminated
            and a.truncated == b.truncated and a.info == b.info)


def by_env(episodes: list[Episode], n_envs: int) -> list[list[Episode]]:
    """Episodes grouped by env id, each group in order of completion."""
    return [[ep for ep in episodes if ep.env_id == i] for i in range(n_envs)]


def complete(ep: Episode) -> bool:
    """The episode has every transition of its env's episode, with the right end."""
    t, length = ep.obs[:, 1], int(ep.obs[0, 2])
    return (len(ep) == length and np.array_equal(t, np.arange(length))
            and ep.final_obs[1] == length and ep.terminated != ep.truncated
            and ep.actions.shape == (length, 2) and ep.extras["value"].shape == (length,))


def collect_in_pieces(pool: EnvPool, pieces=(7, 1, 40, 25)) -> list[Episode]:
    """Several collect calls, so episodes in flight cross call boundaries."""
    return [ep for n in pieces for ep in pool.collect(policy, n, timeout=30)]


#: how long a test waits for every env to reach its episode count: a deadline, not a count of
#: collect calls -- a restarted worker re-imports its env module (a second or more on a loaded
#: 2-core host) while the live workers finish many short episodes (CI was flaky)
WAIT_S = 60.0


def collect_until(pool: EnvPool, pol, n_envs: int, each: int,
                  episodes: list[Episode] | None = None) -> list[Episode]:
    """``episodes`` and more collect calls until every env has ``each`` episodes (or
    ``WAIT_S`` passed: the caller's assertions then say what is missing)."""
    episodes = list(episodes or [])
    deadline = time.monotonic() + WAIT_S
    while min(map(len, by_env(episodes, n_envs))) < each and time.monotonic() < deadline:
        episodes += pool.collect(pol, 25, timeout=30)
    return episodes


def until_two_each(pool: EnvPool, episodes: list[Episode], n_envs: int) -> list[Episode]:
    """More collect calls until every env has two episodes: the async pool serves
    whichever env is ready, so on a slow host one env may lag."""
    return collect_until(pool, policy, n_envs, 2, episodes)


def test_async_and_sync_twins_match_sequential_runs():
    """Async and sync pools give every env the same episodes as running it alone."""
    n_envs = 5
    env_fn = functools.partial(counting_env, delay=0.002)
    with EnvPool(env_fn, n_envs, 2, seed=SEED, mode="async") as pool_a, \
            EnvPool(env_fn, n_envs, 2, seed=SEED, mode="sync") as pool_s:
        got_a = by_env(until_two_each(pool_a, collect_in_pieces(pool_a), n_envs), n_envs)
        got_s = by_env(until_two_each(pool_s, collect_in_pieces(pool_s), n_envs), n_envs)
    for i in range(n_envs):
        ref = reference(i, SEED + i, max(len(got_a[i]), len(got_s[i])))
        assert all(same(ep, r) for ep, r in zip(got_a[i], ref)), f"async env {i}"
        assert all(same(ep, r) for ep, r in zip(got_s[i], ref)), f"sync env {i}"
        assert min(len(got_a[i]), len(got_s[i])) >= 2
    assert len({len(ep) for group in got_a for ep in group}) > 1


def test_terminal_and_reset_observations():
    """An episode ends on the env's final observation; the next starts from a reset one."""
    with EnvPool(counting_env, 3, 2, seed=SEED) as pool:
        groups = by_env(until_two_each(pool, pool.collect(policy, 60), 3), 3)
    for group in groups:
        assert len(group) >= 2
        for ep, nxt in zip(group, group[1:]):
            assert ep.final_obs[1] == len(ep) == ep.obs[0, 2]
            assert nxt.obs[0, 1] == 0 and not np.array_equal(nxt.obs[0], ep.final_obs)
            assert ep.info["t"] == len(ep) and ep.info["x"] == pytest.approx(ep.final_obs[3])


def test_min_steps_honoured_with_complete_episodes_only():
    """collect stops at the first episode that reaches min_steps; all are complete."""
    with EnvPool(counting_env, 4, 2, seed=SEED) as pool:
        for min_steps in (1, 5, 30, 13):
            episodes = pool.collect(policy, min_steps)
            lengths = [len(ep) for ep in episodes]
            assert sum(lengths) >= min_steps > sum(lengths[:-1])
            assert all(complete(ep) for ep in episodes)
        assert pool.collect(policy, 0) == []


def test_counters_count_real_transitions():
    """Every action issued is one real transition, received or still in flight."""
    issued, batches = [0], []

    def counting_policy(obs):
        issued[0] += len(obs)
        batches.append(obs[:, 0].astype(int).tolist())
        return policy(obs)

    for mode in ("async", "sync"):
        issued[0], batches[:] = 0, []
        with EnvPool(counting_env, 3, 2, seed=SEED, mode=mode) as pool:
            episodes = [ep for n in (10, 20) for ep in pool.collect(counting_policy, n)]
            returned = [len(ep) for ep in episodes]
            stats = pool.stats()
            stepping = pool.states().count(EnvState.STEPPING)
        assert stats["steps"] == sum(returned) + stats["pending_steps"]
        assert issued[0] == stats["steps"] + stepping
        assert stats["episodes"] == len(episodes)
        assert stats["dropped_episodes"] == stats["restarts"] == 0
        assert all(len(set(b)) == len(b) for b in batches)
        if mode == "sync":
            assert all(sorted(b) == [0, 1, 2] for b in batches)


def first_life(group: list[Episode], env_id: int) -> int:
    """How many of env ``env_id``'s episodes come before its worker's restart."""
    ref = reference(env_id, SEED + env_id, len(group))
    return next((k for k, (ep, r) in enumerate(zip(group, ref)) if not same(ep, r)),
                len(group))


def test_killed_worker_is_restarted_and_data_stays_complete():
    """kill -9 of a worker: it restarts with fresh seeds, its episodes in flight are
    dropped and counted, and what collect returns is still complete and correct."""
    n_envs, killed, episodes = 4, [], []

    with EnvPool(counting_env, n_envs, 2, seed=SEED) as pool:
        victims = pool.groups[1]

        def killing_policy(obs):
            if not killed and any(int(i) in victims and t >= 1 for i, t in obs[:, :2]):
                killed.append(pool.worker_pids()[1])
                os.kill(killed[0], signal.SIGKILL)
            return policy(obs)

        def second_lives() -> int:
            groups = by_env(episodes, n_envs)
            return sum(len(groups[i]) - first_life(groups[i], i) for i in victims)

        deadline = time.monotonic() + WAIT_S
        while second_lives() < 3 and time.monotonic() < deadline:
            episodes += pool.collect(killing_policy, 50, timeout=30)
        stats, pids = pool.stats(), pool.worker_pids()
    assert killed and pids[1] != killed[0] and second_lives() >= 3
    assert stats["restarts"] == 1 and stats["dropped_episodes"] >= 1
    assert stats["steps"] == sum(map(len, episodes)) + stats["pending_steps"] \
        + stats["dropped_steps"]
    assert all(complete(ep) for ep in episodes)
    check_second_lives(episodes, n_envs, victims)


def check_second_lives(episodes: list[Episode], n_envs: int, victims: list[int]) -> None:
    """Only the victims' envs changed, and after the restart they run their reseeded
    episodes from the first one."""
    for i, group in enumerate(by_env(episodes, n_envs)):
        cut = first_life(group, i)
        assert i in victims or cut == len(group), f"env {i} of the live worker changed"
        again = reference(i, SEED + i + RESTART_SEED_STRIDE, len(group) - cut)
        assert all(same(ep, r) for ep, r in zip(group[cut:], again)), f"env {i}"
        assert i not in victims or len(group) > cut, f"env {i} did not run again"


@pytest.mark.parametrize("fail_at", ["make", "reset", "step"])
def test_worker_error_reraised_with_index_and_traceback(fail_at):
    """An env raising in make/reset/step re-raises with worker, env and traceback."""
    env_fn = functools.partial(counting_env, fail_env=2, fail_at=fail_at)
    pool = None
    with pytest.raises(PoolWorkerError) as caught:
        pool = EnvPool(env_fn, 3, 2, seed=SEED)
        pool.collect(policy, 100, timeout=30)
    message = str(caught.value)
    assert "worker 1" in message and "env 2" in message
    assert "Traceback" in message and f"ValueError: boom in {fail_at}" in message
    if pool is not None:
        with pytest.raises(RuntimeError, match="closed"):
            pool.collect(policy, 1)
        pool.close()


def test_bad_arguments_are_user_errors():
    """Bad env/worker counts, modes and start methods are KicklabErrors; envs split evenly."""
    for kwargs in ({"n_envs": 1, "workers": 2}, {"n_envs": 2, "workers": 0},
                   {"n_envs": 2, "workers": 1, "mode": "lockstep"},
                   {"n_envs": 2, "workers": 1, "start_method": "teleport"}):
        with pytest.raises(KicklabError):
            EnvPool(counting_env, **kwargs)
    assert split_envs(7, 3) == [[0, 1, 2], [3, 4], [5, 6]]


def test_bad_policy_output_raises_and_leaves_pool_usable():
    """A policy returning the wrong shape raises ValueError; the pool then goes on."""
    def wrong(obs):
        return np.zeros((len(obs), 3)), {}

    with EnvPool(counting_env, 3, 2, seed=SEED) as pool:
        with pytest.raises(ValueError, match="shape"):
            pool.collect(wrong, 10)
        groups = by_env(pool.collect(policy, 30), 3)
    for i, group in enumerate(groups):
        assert all(same(ep, r) for ep, r in zip(group, reference(i, SEED + i, len(group))))


def test_close_twice_is_safe_and_stops_workers():
    """close() twice is fine, the workers are gone, and a closed pool refuses to collect."""
    pool = EnvPool(counting_env, 2, 2, seed=SEED)
    procs = list(pool._procs)
    pool.collect(policy, 5)
    pool.close()
    pool.close()
    assert not any(p.is_alive() for p in procs)
    with pytest.raises(RuntimeError, match="closed"):
        pool.collect(policy, 1)


def slow_env(env_id: int) -> CountingEnv:
    """A toy env whose every step takes 0.6 s."""
    return CountingEnv(env_id, delay=0.6)


@pytest.mark.parametrize("stop", [None, lambda: False])
def test_timeout_names_silent_workers(stop):
    """No answer within the timeout raises TimeoutError naming the silent workers, also
    when collect polls a stop() more often than the timeout."""
    with EnvPool(slow_env, 3, 2, seed=SEED) as pool:
        with pytest.raises(TimeoutError, match=r"worker 0 \(envs \[0, 1\]\), worker 1"):
            pool.collect(policy, 1000, timeout=0.45, stop=stop)


def kick_env(env_id: int) -> gym.Env:
    """The real NAOToe straight-kick env."""
    from kicklab.env import make_env

    return make_env("naotoe", "straight")


def first_episodes(mode: str) -> dict[int, Episode]:
    """The first episode of each of 2 real envs under a zero action."""

    def zero(obs):
        return np.zeros((len(obs), 28), np.float32), {}

    found: dict[int, Episode] = {}
    with EnvPool(kick_env, 2, 2, seed=SEED, mode=mode) as pool:
        assert pool.observation_space.shape == (120,) and pool.action_space.shape == (28,)
        while len(found) < 2:
            for ep in pool.collect(zero, 1, timeout=60):
                found.setdefault(ep.env_id, ep)
    return found


def test_real_kick_env_same_first_episodes_in_both_modes():
    """On the real kick env the first episode of each env is the same async and sync."""
    got_a, got_s = first_episodes("async"), first_episodes("sync")
    for i in range(2):
        a, s = got_a[i], got_s[i]
        assert a.terminated and 1 <= len(a) <= 18 and a.obs.shape == (len(a), 120)
        assert np.array_equal(a.obs, s.obs) and np.array_equal(a.rewards, s.rewards)
        assert np.array_equal(a.final_obs, s.final_obs)
        assert a.info["distance"] == s.info["distance"]


def test_a_worker_answers_each_batch_of_actions_in_one_message():
    """A worker replies to one "act" with one message: a step row per env acted on, and the
    first observation of every env whose episode ended in it."""
    import multiprocessing as mp
    import threading

    from kicklab.pool import _recv, _send, _WorkerLoop

    ours, theirs = mp.Pipe(duplex=True)
    ids = [3, 4, 5]
    loop = _WorkerLoop(theirs, counting_env, ids, [SEED + i for i in ids])
    thread = threading.Thread(target=loop.run, daemon=True)
    thread.start()
    assert _recv(ours)[0] == "ready"
    kind, steps, resets = _recv(ours)
    assert (kind, steps, [env_id for env_id, _ in resets]) == ("steps", [], ids)
    lengths = {env_id: int(obs[2]) for env_id, obs in resets}
    for t in range(1, 8):
        active = [i for i in ids if lengths[i] >= t]
        _send(ours, ("act", active, np.zeros((len(active), 2), np.float32)))
        kind, steps, resets = _recv(ours)
        assert [row[0] for row in steps] == active
        assert [env_id for env_id, _ in resets] == [i for i in active if lengths[i] == t]
        assert not ours.poll(0.05)  # nothing more for this batch
    _send(ours, ("close",))
    thread.join(5)
    assert not thread.is_alive()


def test_a_residual_init_kick_reads_as_one():
    """The init kick's metadata names its base for a residual kick (``ppo``), so a pool
    benchmark can refuse it, and names none for a plain trained kick."""
    from kicklab.profile import Profile
    from kicklab.warmstart import check_init
    from tests.kickfiles import NAO_WORLD1

    root = Path(__file__).resolve().parents[1]
    residual = Profile(name="t", init=str(root / "kicklab/kicks/ppo.kick"))
    plain = Profile(name="t", robot="nao", init=str(NAO_WORLD1))
    assert "base" in check_init(residual)[1]
    assert "base" not in check_init(plain)[1]


def _kill_and_restart(marker: Path, deaths: int) -> tuple[list[str], EnvPool]:
    """Kill worker 1 of a pool whose restarted worker dies ``deaths`` times while it is
    built; collect until it is back (or the pool gives up); the pool's events."""
    events: list[str] = []
    env_fn = functools.partial(dying_env, marker=str(marker))
    pool = EnvPool(env_fn, 4, 2, seed=SEED, on_event=events.append)
    episodes = collect_until(pool, policy, 4, 1)
    marker.write_text(str(deaths))
    os.kill(pool.worker_pids()[1], signal.SIGKILL)
    collect_until(pool, policy, 4, 2, episodes)
    return events, pool


def test_restart_that_dies_is_tried_again_and_logged(tmp_path):
    """A worker that dies while it is restarted is restarted again; every death and the
    restart reach ``on_event`` with their cause, and the envs run again."""
    events, pool = _kill_and_restart(tmp_path / "deaths", MAX_RESTART_TRIES - 1)
    with pool:
        more = collect_until(pool, policy, 4, 3)
    assert sum("died while restarting (exit code 3)" in e for e in events) == 2, events
    assert any("died (killed by signal 9 (SIGKILL))" in e for e in events), events
    assert any("restarted (restart 1" in e for e in events), events
    assert min(map(len, by_env(more, 4))) >= 3 and pool.stats()["restarts"] == 1


def test_restart_that_keeps_dying_raises_after_bounded_tries(tmp_path):
    """A worker whose restart dies ``MAX_RESTART_TRIES`` times in a row ends the pool with a
    ``PoolWorkerError`` that says so; the pool is closed."""
    with pytest.raises(PoolWorkerError, match=rf"could not be restarted: it died "
                       rf"{MAX_RESTART_TRIES} times in a row.*exit code 3") as caught:
        _, pool = _kill_and_restart(tmp_path / "deaths", 10)
    assert "worker 1" in str(caught.value)
