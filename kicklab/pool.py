"""Async env pool: worker processes that each own several envs.

The learner takes whichever envs are ready, computes their actions in one batched policy
call and sends each worker its rows in one message.  A worker steps those envs, resets
at once every env whose episode ended, and answers with one message holding all of it.
So the learner wakes once per worker batch rather than once per env step, and a worker's
envs stay together in one policy call: on a machine where the learner shares the cores
with the workers, every wake-up and every call is taken from the workers (BENCHMARKS.md).
Per-env trajectories live in the pool, so a rollout is made of real, complete episodes
only: no dummy observations, no ignored actions, no stale observations. ``mode="sync"``
is the lockstep twin (every env acts each round, like SB3's ``SubprocVecEnv``); for a
deterministic policy both modes give every env the same sequence of episodes.

``acting="workers"`` moves the policy into the workers: ``collect`` sends each worker a
picklable numpy policy (``WorkerPolicy``), the workers step their envs with it on their
own, and send only complete episodes back.  The learner then takes no CPU from the workers
while they collect and wakes once per finished episode instead of once per batch step (on
a 2-core machine the learner's share was most of the gap to the ideal rate, BENCHMARKS.md).
Each env draws its action noise from its own generator, seeded like its first reset, so an
env's episodes do not depend on how envs are spread over the workers.  ``noise_hold`` h
holds a share h of the noise variance for a whole episode (sqrt(h) x one draw per episode
+ sqrt(1 - h) x a fresh draw per step: still one standard normal per step, correlated h
between the steps of an episode), which explores like an offset held for the kick.

Protocol (tuples over one duplex pipe per worker)::

    worker -> pool   ("ready", observation_space, action_space)   once, envs built
                     ("steps", steps, resets)                     the worker's envs moved:
                         steps:  [(env_id, obs, reward, terminated, truncated, info), ...]
                                 one per env of the last "act" (none at the start)
                         resets: [(env_id, first_obs), ...] the envs that (re)started
                     ("error", env_id, formatted_traceback)       then the worker exits
                     ("episodes", [Episode, ...])                 acting="workers": the
                                                                  episodes that just ended
    pool -> worker   ("act", env_ids, actions)                    one row per env id
                     ("run", policy)   acting="workers": step the envs with this policy
                     ("pause",)        acting="workers": stop stepping until the next run
                     ("close",)

Each env of the pool is in one of the ``EnvState`` states; a message that does not fit
the state of its env is a protocol error and raises. Messages are plain pickles sent as
bytes, and the pool waits on a selector it keeps (``Connection.send``/``poll`` and
``connection.wait`` build a pickler or a selector per call, which costs as much as a
physics step of a small env).
"""

from __future__ import annotations

import contextlib
import enum
import math
import multiprocessing as mp
import os
import pickle
import selectors
import signal
import sys
import time
import traceback
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from kicklab.errors import KicklabError

EnvFn = Callable[[int], gym.Env]
PolicyFn = Callable[[np.ndarray], tuple[np.ndarray, dict[str, np.ndarray]]]
MODES = ("async", "sync")
ACTING = ("learner", "workers")
#: the action-noise generator of env i is seeded with (first reset seed of env i, NOISE_KEY)
NOISE_KEY = 7_919
#: a restarted worker's env i resets first with seed + i + RESTART_SEED_STRIDE * restarts
RESTART_SEED_STRIDE = 1_000_003
CLOSE_JOIN_S = 2.0
#: how many times in a row a restarted worker may die before its envs are built before the
#: pool gives up (a first start that dies is not retried: its env_fn is broken)
MAX_RESTART_TRIES = 3
#: longest wait between two ``stop()`` checks of ``collect``
POLL_S = 0.2
_PIPE_ERRORS = (EOFError, OSError)


class CollectStopped(Exception):
    """``collect`` ended early because its ``stop()`` said so; the pool stays usable."""


class PoolWorkerError(RuntimeError):
    """An env failed inside a worker; the message names the worker, the env and the
    worker's traceback. The pool is closed when this is raised."""


@dataclass
class Episode:
    """One complete episode of one env, as the policy saw and acted in it."""

    env_id: int
    #: (T, obs_dim) the observation at which each action was taken
    obs: np.ndarray
    #: (T, act_dim) the actions the policy returned (unclipped)
    actions: np.ndarray
    #: (T,) the rewards
    rewards: np.ndarray
    #: per-step arrays the policy returned with the actions (e.g. values, log_probs)
    extras: dict[str, np.ndarray]
    #: the observation returned by the last step
    final_obs: np.ndarray
    terminated: bool
    truncated: bool
    #: the info of the last step
    info: dict

    def __len__(self) -> int:
        """The number of transitions T."""
        return len(self.rewards)


class WorkerPolicy(Protocol):
    """A policy the workers run themselves (``acting="workers"``): picklable, numpy only."""

    def act(self, obs: np.ndarray, noise: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Actions (k, act_dim) and per-row extras for observations (k, obs_dim), given one
        standard-normal draw (k, act_dim) per row from each env's own noise generator."""


class EnvState(enum.Enum):
    """Where one env of the pool stands."""

    RESETTING = "resetting"  # the worker owes a reset observation
    WAITING_ACTION = "waiting_action"  # the pool holds an observation and owes an action
    STEPPING = "stepping"  # the worker owes the result of an action
    WORKER_ACTING = "worker_acting"  # acting="workers": the worker runs the env itself


@dataclass
class _Trajectory:
    """The transitions of an episode in flight."""

    obs: list[np.ndarray] = field(default_factory=list)
    actions: list[np.ndarray] = field(default_factory=list)
    rewards: list[float] = field(default_factory=list)
    extras: list[dict[str, np.ndarray]] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.rewards)

    def episode(self, env_id: int, final_obs: np.ndarray, terminated: bool,
                truncated: bool, info: dict) -> Episode:
        """The finished episode as arrays."""
        extras = {k: np.stack([row[k] for row in self.extras]) for k in self.extras[0]}
        return Episode(env_id, np.stack(self.obs), np.stack(self.actions),
                       np.asarray(self.rewards, dtype=np.float64), extras, final_obs,
                       terminated, truncated, info)


@dataclass
class _Slot:
    """The pool's side of one env: its state, current observation and trajectory."""

    env_id: int
    worker: int
    state: EnvState = EnvState.RESETTING
    obs: np.ndarray | None = None
    traj: _Trajectory = field(default_factory=_Trajectory)


# --- inside a worker process ------------------------------------------------------------
class _EnvFailure(Exception):
    """An env (or env_fn) raised; carries the env id and the formatted traceback."""

    def __init__(self, env_id: int, text: str) -> None:
        super().__init__(env_id, text)
        self.env_id, self.text = env_id, text


class _WorkerLoop:
    """A worker: builds and resets its envs, then answers each batch of actions with one
    message: the results of the steps, and the first observation of every env whose episode
    ended in the batch, reset at once.  So the pool wakes once per batch, and a worker's envs
    stay in one batch (the learner computes their actions in one call)."""

    def __init__(self, conn: Connection, env_fn: EnvFn, env_ids: list[int],
                 seeds: list[int], acting: str = "learner", noise_hold: float = 0.0) -> None:
        self.conn, self.env_fn = conn, env_fn
        self.envs: dict[int, gym.Env] = {}
        self.env_ids, self.seeds, self.acting = env_ids, seeds, acting
        self.noise_hold = noise_hold
        self.handlers = {"act": self._act, "run": self._run, "pause": self._pause,
                         "close": self._close}
        self.running = True
        self.local: _LocalActing | None = None
        self.policy: WorkerPolicy | None = None

    def run(self) -> None:
        """Serve the pool until it says close (or goes away)."""
        try:
            self._build()
            first = [self._reset(i, s) for i, s in zip(self.env_ids, self.seeds)]
            if self.acting == "workers":
                self.local = _LocalActing(self, dict(first))
            else:
                _send(self.conn, ("steps", [], first))
            while self.running:
                if self.policy is not None and not self.local.message_waiting():
                    self.local.step_all(self.policy)
                    continue
                message = _recv(self.conn)
                self.handlers[message[0]](*message[1:])
        except _EnvFailure as failure:
            _send(self.conn, ("error", failure.env_id, failure.text))
        finally:
            self._close()

    def _build(self) -> None:
        for env_id in self.env_ids:
            self.envs[env_id] = _guarded(env_id, self.env_fn, env_id)
        _limit_torch_threads()
        first = self.envs[self.env_ids[0]]
        _send(self.conn, ("ready", first.observation_space, first.action_space))

    def _reset(self, env_id: int, seed: int | None) -> tuple[int, np.ndarray]:
        obs, _ = _guarded(env_id, self.envs[env_id].reset, seed=seed)
        return env_id, obs

    def _act(self, env_ids: list[int], actions: np.ndarray) -> None:
        rows, ended = [], []
        for env_id, action in zip(env_ids, actions):
            obs, reward, terminated, truncated, info = _guarded(
                env_id, self.envs[env_id].step, action)
            rows.append((env_id, obs, float(reward), bool(terminated), bool(truncated), info))
            if terminated or truncated:
                ended.append(env_id)
        _send(self.conn, ("steps", rows, [self._reset(env_id, None) for env_id in ended]))

    def _run(self, policy: WorkerPolicy) -> None:
        self.policy = policy

    def _pause(self) -> None:
        self.policy = None

    def _close(self) -> None:
        self.running = False
        for env in self.envs.values():
            env.close()
        self.envs.clear()


class _LocalActing:
    """A worker's side of ``acting="workers"``: its envs' observations, episodes in flight
    and noise generators; one ``step_all`` steps every env once with the worker's policy."""

    def __init__(self, loop: _WorkerLoop, first_obs: dict[int, np.ndarray]) -> None:
        self.loop, self.obs = loop, first_obs
        self.trajs = {env_id: _Trajectory() for env_id in loop.env_ids}
        self.noise = {env_id: np.random.default_rng([seed, NOISE_KEY])
                      for env_id, seed in zip(loop.env_ids, loop.seeds)}
        self.space = loop.envs[loop.env_ids[0]].action_space
        self.held: dict[int, np.ndarray] = {}
        self.selector = selectors.DefaultSelector()
        self.selector.register(loop.conn, selectors.EVENT_READ)

    def message_waiting(self) -> bool:
        """True when the pool has sent something (checked between batches)."""
        return bool(self.selector.select(0))

    def step_all(self, policy: WorkerPolicy) -> None:
        """One action for every env; the episodes that ended go to the pool in one message."""
        ids = self.loop.env_ids
        obs = np.stack([self.obs[i] for i in ids]).astype(np.float32, copy=False)
        noise = np.stack([self._draw(i) for i in ids])
        actions, extras = _guarded(ids[0], self._act, policy, obs, noise)
        sent = _clip_to(self.space, actions)
        ended = []
        for j, env_id in enumerate(ids):
            traj = self.trajs[env_id]
            traj.obs.append(obs[j])
            traj.actions.append(actions[j])
            traj.extras.append({name: value[j] for name, value in extras.items()})
            new, reward, terminated, truncated, info = _guarded(
                env_id, self.loop.envs[env_id].step, sent[j])
            traj.rewards.append(float(reward))
            if terminated or truncated:
                ended.append(traj.episode(env_id, new, bool(terminated), bool(truncated), info))
                self.trajs[env_id] = _Trajectory()
                new = self.loop._reset(env_id, None)[1]
            self.obs[env_id] = new
        if ended:
            _send(self.loop.conn, ("episodes", ended))

    def _draw(self, env_id: int) -> np.ndarray:
        """Env ``env_id``'s standard-normal draw for its next step: with ``noise_hold`` h,
        sqrt(h) x a draw held for the whole episode + sqrt(1 - h) x a fresh one."""
        rng, hold = self.noise[env_id], self.loop.noise_hold
        if hold == 0.0:
            return rng.standard_normal(self.space.shape)
        if not self.trajs[env_id]:
            self.held[env_id] = rng.standard_normal(self.space.shape)
        fresh = rng.standard_normal(self.space.shape)
        return math.sqrt(hold) * self.held[env_id] + math.sqrt(1.0 - hold) * fresh

    def _act(self, policy: WorkerPolicy, obs: np.ndarray,
             noise: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        return _check_policy_output(*policy.act(obs, noise), len(obs), self.space.shape)


def _send(conn: Connection, message: tuple) -> None:
    """One message as a plain pickle."""
    conn.send_bytes(pickle.dumps(message, pickle.HIGHEST_PROTOCOL))


def _recv(conn: Connection) -> tuple:
    """The next message (both ends are this module, so unpickling is safe)."""
    return pickle.loads(conn.recv_bytes())


def _guarded(env_id: int, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)``, any exception turned into an ``_EnvFailure`` of ``env_id``."""
    try:
        return fn(*args, **kwargs)
    except Exception as exc:
        raise _EnvFailure(env_id, traceback.format_exc()) from exc


def _limit_torch_threads() -> None:
    """One torch thread per worker, if torch is loaded (never imports it)."""
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


def _worker_main(conn: Connection, env_fn: EnvFn, env_ids: list[int], seeds: list[int],
                 acting: str = "learner", noise_hold: float = 0.0) -> None:
    """Entry point of a worker process; Ctrl-C is the parent's to handle."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _silence_stdout()
    try:
        _WorkerLoop(conn, env_fn, env_ids, seeds, acting, noise_hold).run()
    except _PIPE_ERRORS:
        pass  # the pool went away


def _silence_stdout() -> None:
    """Send the worker's C-level stdout (PyBullet's start-up banner per env) to /dev/null, so
    it does not tear the parent's live view; stderr (warnings, errors) stays."""
    with contextlib.suppress(OSError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        os.close(devnull)


# --- in the learner -----------------------------------------------------------------------
def split_envs(n_envs: int, workers: int) -> list[list[int]]:
    """Env ids 0..n_envs-1 in contiguous blocks over ``workers``, sizes differing by <= 1."""
    return [[int(i) for i in block] for block in np.array_split(np.arange(n_envs), workers)]


def _check_args(n_envs: int, workers: int, mode: str, start_method: str, acting: str,
                noise_hold: float) -> None:
    if workers < 1 or n_envs < workers:
        raise KicklabError(f"need 1 <= workers <= envs, got {workers} workers for "
                           f"{n_envs} envs")
    if mode not in MODES:
        raise KicklabError(f"unknown pool mode {mode!r}; valid modes: {', '.join(MODES)}")
    if acting not in ACTING:
        raise KicklabError(f"unknown pool acting {acting!r}; valid: {', '.join(ACTING)}")
    if acting == "workers" and mode == "sync":
        raise KicklabError("the lockstep twin (mode 'sync') acts in the learner; "
                           "acting 'workers' needs mode 'async'")
    if not 0.0 <= noise_hold <= 1.0:
        raise KicklabError(f"noise_hold must be in [0, 1], got {noise_hold:g}")
    if noise_hold and acting != "workers":
        raise KicklabError("noise_hold needs acting 'workers' (the workers draw the noise)")
    if start_method not in mp.get_all_start_methods():
        raise KicklabError(f"unknown start method {start_method!r}; valid: "
                           f"{', '.join(mp.get_all_start_methods())}")


def _clip_to(space: gym.Space, actions: np.ndarray) -> np.ndarray:
    """``actions`` clipped to a Box space (other spaces: unchanged)."""
    if isinstance(space, gym.spaces.Box):
        return np.clip(actions, space.low, space.high).astype(space.dtype, copy=False)
    return actions


def _check_policy_output(actions: Any, extras: dict[str, Any], k: int,
                         act_shape: tuple[int, ...]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Copies of the policy's outputs as arrays, their leading dimensions checked."""
    actions = np.array(actions)
    if actions.shape != (k, *act_shape):
        raise ValueError(f"policy returned actions of shape {actions.shape}, "
                         f"expected {(k, *act_shape)}")
    checked = {name: np.array(value) for name, value in extras.items()}
    for name, value in checked.items():
        if value.shape[:1] != (k,):
            raise ValueError(f"policy extra {name!r} has shape {value.shape}, "
                             f"expected leading dimension {k}")
    return actions, checked


class EnvPool:
    """``n_envs`` envs built by ``env_fn(env_id)`` in ``workers`` processes.

    Env i resets first with seed ``seed + i`` and unseeded afterwards, so its episodes
    depend only on (seed, i) and the policy. A worker that dies is restarted with fresh
    envs (their episodes in flight are dropped and counted); a restart that dies before
    its envs are built is tried again, up to ``MAX_RESTART_TRIES`` times in a row. An env
    that raises, or a worker that cannot be restarted, raises ``PoolWorkerError``.
    ``on_event(text)`` hears of every worker death and restart, with its cause.  Use as a
    context manager or call ``close``.
    """

    def __init__(self, env_fn: EnvFn, n_envs: int, workers: int, seed: int = 0,
                 mode: str = "async", start_method: str = "forkserver",
                 acting: str = "learner", noise_hold: float = 0.0,
                 on_event: Callable[[str], None] | None = None) -> None:
        _check_args(n_envs, workers, mode, start_method, acting, noise_hold)
        self.on_event = on_event
        self.env_fn, self.n_envs, self.workers = env_fn, n_envs, workers
        self.seed, self.mode, self.acting, self.noise_hold = seed, mode, acting, noise_hold
        self._policy: WorkerPolicy | None = None  # acting="workers": the policy running
        self._quiet_since = 0.0  # when a worker last answered (for ``collect``'s timeout)
        self.groups = split_envs(n_envs, workers)
        self.observation_space: gym.Space | None = None
        self.action_space: gym.Space | None = None
        self.steps = self.episodes = self.dropped_episodes = self.dropped_steps = 0
        self.restarts = 0
        self._ctx = mp.get_context(start_method)
        self._selector = selectors.DefaultSelector()
        self._slots = [_Slot(i, w) for w, group in enumerate(self.groups) for i in group]
        self._procs: list[Any] = [None] * workers
        self._conns: list[Connection | None] = [None] * workers
        self._ready = [False] * workers
        self._restart_counts = [0] * workers
        self._failed_tries = [0] * workers  # restarts in a row that died before "ready"
        self._waiting: dict[int, None] = {}  # env ids in WAITING_ACTION, in arrival order
        self._done: deque[Episode] = deque()
        self._handlers = {"ready": self._on_ready, "steps": self._on_steps,
                          "episodes": self._on_episodes, "error": self._on_error}
        self._closed = False
        try:
            for w in range(workers):
                self._start(w)
            while not all(self._ready):
                self._pump(None)
        except BaseException:
            self.close()
            raise

    # --- public API -------------------------------------------------------------------
    def collect(self, policy: PolicyFn | WorkerPolicy, min_steps: int,
                timeout: float | None = None,
                stop: Callable[[], bool] | None = None,
                latest: Callable[[], WorkerPolicy] | None = None) -> list[Episode]:
        """Complete episodes, in order of completion, until they hold >= ``min_steps``
        transitions; the last one returned is the one that reached ``min_steps``.

        Episodes in flight (and any completed beyond the last returned) are kept for the
        next call. ``policy`` maps an observation batch (k, obs_dim) to actions (k,
        act_dim) and a dict of per-row extras; the envs get the actions clipped to the
        action space, the episodes keep them as returned.  With ``acting="workers"`` it is
        a ``WorkerPolicy``, sent to the workers, which pause when the call returns.
        ``TimeoutError`` if no worker answers within ``timeout`` seconds (the pool stays
        usable); Ctrl-C closes it.  ``stop()``, polled while waiting, ends the call early
        with ``CollectStopped`` (episodes so far stay in the pool).  ``latest()`` (acting
        "workers"), polled the same way, gives the policy to act with: one other than the
        running one is sent to the workers, which act with it from their next step (a
        learner that updates while the pool collects)."""
        if self._closed:
            raise RuntimeError("the pool is closed")
        episodes: list[Episode] = []
        total = 0
        self._quiet_since = time.monotonic()
        try:
            if self.acting == "workers":
                self._run_workers(policy)
            while total < min_steps:
                if self._done:
                    episodes.append(self._done.popleft())
                    total += len(episodes[-1])
                    self.episodes += 1
                    continue
                if stop is not None and stop():
                    self._done.extendleft(reversed(episodes))
                    self.episodes -= len(episodes)
                    raise CollectStopped
                if self.acting == "learner" and self._should_act():
                    self._act(policy)
                if latest is not None and self.acting == "workers":
                    self._refresh(latest())
                self._pump(timeout, polling=stop is not None or latest is not None)
        except KeyboardInterrupt:
            self.close()
            raise
        finally:
            self._pause_workers()
        return episodes

    def worker_pids(self) -> list[int]:
        """The process id of each worker (changes when a worker is restarted)."""
        return [proc.pid for proc in self._procs]

    def states(self) -> list[EnvState]:
        """The state of each env, by env id."""
        return [slot.state for slot in self._slots]

    def stats(self) -> dict[str, int | str]:
        """Counters: ``steps`` (real transitions received, dropped ones included),
        ``episodes`` (complete episodes returned by ``collect``), ``dropped_episodes`` /
        ``dropped_steps`` (lost with a dead worker), ``restarts``, and ``pending_steps``
        (transitions received but not yet returned: episodes in flight or held back)."""
        return {"mode": self.mode, "n_envs": self.n_envs, "workers": self.workers,
                "steps": self.steps, "episodes": self.episodes,
                "dropped_episodes": self.dropped_episodes,
                "dropped_steps": self.dropped_steps, "restarts": self.restarts,
                "pending_steps": sum(len(slot.traj) for slot in self._slots)
                + sum(len(ep) for ep in self._done)}

    def close(self) -> None:
        """Stop the workers and their envs; safe to call twice."""
        if self._closed:
            return
        self._closed = True
        for conn in self._conns:
            _send_quietly(conn, ("close",))
        for w in range(self.workers):
            self._stop_process(w, CLOSE_JOIN_S)
        self._selector.close()

    def __enter__(self) -> EnvPool:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    # --- acting -------------------------------------------------------------------------
    def _should_act(self) -> bool:
        """Async: any env waits for an action. Sync: every env does."""
        if self.mode == "sync":
            return len(self._waiting) == self.n_envs
        return bool(self._waiting)

    def _act(self, policy: PolicyFn) -> None:
        """One batched policy call for the waiting envs; one message per worker."""
        slots = [self._slots[env_id] for env_id in self._waiting]
        obs = np.stack([slot.obs for slot in slots]).astype(np.float32, copy=False)
        actions, extras = _check_policy_output(*policy(obs), len(slots),
                                               self.action_space.shape)
        sent = self._clip(actions)
        self._waiting.clear()  # only now: a policy that raises leaves the pool as it was
        rows: dict[int, list[int]] = {}
        for j, slot in enumerate(slots):
            slot.traj.obs.append(slot.obs)
            slot.traj.actions.append(actions[j])
            slot.traj.extras.append({name: value[j] for name, value in extras.items()})
            slot.state = EnvState.STEPPING
            rows.setdefault(slot.worker, []).append(j)
        for w, js in rows.items():
            self._send(w, ("act", [slots[j].env_id for j in js], sent[js]))

    def _clip(self, actions: np.ndarray) -> np.ndarray:
        return _clip_to(self.action_space, actions)

    def _send(self, w: int, message: tuple) -> None:
        try:
            _send(self._conns[w], message)
        except _PIPE_ERRORS:
            self._on_dead(w)

    def _run_workers(self, policy: WorkerPolicy) -> None:
        """acting="workers": every worker steps its envs with ``policy`` from now on."""
        if not callable(getattr(policy, "act", None)):
            raise TypeError("a pool with acting='workers' needs a WorkerPolicy "
                            "(an object with act(obs, noise))")
        self._policy = policy
        for w in range(self.workers):
            if self._ready[w]:
                self._send(w, ("run", policy))

    def _refresh(self, policy: WorkerPolicy) -> None:
        """acting="workers": switch the running workers to ``policy`` if it is a new one."""
        if policy is not self._policy:
            self._run_workers(policy)

    def _pause_workers(self) -> None:
        """acting="workers": the workers stop stepping (their episodes in flight wait)."""
        if self._policy is None or self._closed:
            return
        self._policy = None
        for w in range(self.workers):
            self._send(w, ("pause",))

    # --- receiving ----------------------------------------------------------------------
    def _pump(self, timeout: float | None, polling: bool = False) -> None:
        """Wait for any worker, then handle every message that is already there.  With
        ``polling`` the wait is at most ``POLL_S`` (the caller checks for a stop), and a
        quiet ``POLL_S`` is not a timeout unless ``timeout`` itself ran out."""
        owing = self._owing_workers()
        if not owing:
            raise RuntimeError("pool protocol error: no worker owes a message")
        wait = timeout
        if polling:
            quiet = time.monotonic() - self._quiet_since
            wait = POLL_S if timeout is None else max(0.0, min(timeout - quiet, POLL_S))
        events = self._selector.select(wait)
        if not events and polling and (
                timeout is None or time.monotonic() - self._quiet_since < timeout):
            return
        if not events:
            silent = ", ".join(f"worker {w} (envs {self.groups[w]})" for w in owing)
            raise TimeoutError(f"no worker answered within {timeout} s; silent: {silent}")
        while events:
            for key, _ in events:
                self._receive(key.data, key.fileobj)
            events = self._selector.select(0)
        self._quiet_since = time.monotonic()

    def _owing_workers(self) -> list[int]:
        if self.acting == "workers":
            return list(range(self.workers)) if self._policy is not None else \
                [w for w in range(self.workers) if not self._ready[w]]
        owe = {slot.worker for slot in self._slots if slot.state is not EnvState.WAITING_ACTION}
        return [w for w in range(self.workers) if w in owe or not self._ready[w]]

    def _receive(self, w: int, conn: Connection) -> None:
        """Handle one message of ``conn`` (if it is still worker w's pipe)."""
        if conn is not self._conns[w]:
            return
        try:
            message = _recv(conn)
        except _PIPE_ERRORS:
            self._on_dead(w)
            return
        self._handlers[message[0]](w, *message[1:])

    def _expect(self, env_id: int, state: EnvState) -> _Slot:
        slot = self._slots[env_id]
        if slot.state is not state:
            raise RuntimeError(f"pool protocol error: env {env_id} is {slot.state.value}, "
                               f"expected {state.value}")
        return slot

    def _on_ready(self, w: int, observation_space: gym.Space, action_space: gym.Space) -> None:
        self._ready[w] = True
        if self._restart_counts[w]:
            self._report(f"worker {w} (envs {self.groups[w]}) restarted "
                         f"(restart {self._restart_counts[w]}, pid {self._procs[w].pid})")
        self._failed_tries[w] = 0
        if self.observation_space is None and w == 0:
            self.observation_space, self.action_space = observation_space, action_space
        if self._policy is not None:  # a worker restarted while the others collect
            self._send(w, ("run", self._policy))
        if self.acting == "workers":
            for env_id in self.groups[w]:
                self._slots[env_id].state = EnvState.WORKER_ACTING

    def _on_reset(self, env_id: int, obs: np.ndarray) -> None:
        slot = self._expect(env_id, EnvState.RESETTING)
        slot.obs, slot.state = obs, EnvState.WAITING_ACTION
        self._waiting[env_id] = None

    def _on_steps(self, w: int, rows: list[tuple], resets: list[tuple]) -> None:
        for row in rows:
            self._on_step(*row)
        for env_id, obs in resets:
            self._on_reset(env_id, obs)

    def _on_episodes(self, w: int, episodes: list[Episode]) -> None:
        for episode in episodes:
            if self._slots[episode.env_id].worker != w:
                raise RuntimeError(f"pool protocol error: worker {w} sent an episode of "
                                   f"env {episode.env_id}")
            self.steps += len(episode)
            self._done.append(episode)

    def _on_step(self, env_id: int, obs: np.ndarray, reward: float,
                 terminated: bool, truncated: bool, info: dict) -> None:
        slot = self._expect(env_id, EnvState.STEPPING)
        slot.traj.rewards.append(reward)
        self.steps += 1
        if terminated or truncated:
            self._done.append(slot.traj.episode(env_id, obs, terminated, truncated, info))
            slot.obs, slot.traj, slot.state = None, _Trajectory(), EnvState.RESETTING
        else:
            slot.obs, slot.state = obs, EnvState.WAITING_ACTION
            self._waiting[env_id] = None

    def _on_error(self, w: int, env_id: int, text: str) -> None:
        self.close()
        raise PoolWorkerError(f"pool worker {w} failed in env {env_id}:\n{text}")

    # --- worker processes -----------------------------------------------------------------
    def _start(self, w: int) -> None:
        """Start worker w with fresh envs (seeds moved on by its number of restarts)."""
        group = self.groups[w]
        shift = RESTART_SEED_STRIDE * self._restart_counts[w]
        seeds = [self.seed + i + shift for i in group]
        conn, child = self._ctx.Pipe(duplex=True)
        proc = self._ctx.Process(target=_worker_main,
                                 args=(child, self.env_fn, group, seeds, self.acting,
                                       self.noise_hold),
                                 name=f"kicklab-pool-{w}", daemon=True)
        proc.start()
        child.close()
        self._selector.register(conn, selectors.EVENT_READ, w)
        self._procs[w], self._conns[w], self._ready[w] = proc, conn, False

    def _on_dead(self, w: int) -> None:
        """Worker w's pipe broke: restart it (again, if it died restarting), unless it never
        got its envs built on its first start or has died ``MAX_RESTART_TRIES`` restarts in
        a row."""
        if self._closed:
            return
        self._stop_process(w, CLOSE_JOIN_S)
        cause, where = _exit_cause(self._procs[w].exitcode), f"worker {w} (envs {self.groups[w]})"
        if not self._ready[w]:
            self._on_dead_starting(w, where, cause)
            return
        self.restarts += 1
        self._restart_counts[w] += 1
        dropped = [slot.env_id for slot in map(self._slots.__getitem__, self.groups[w])
                   if slot.state is not EnvState.RESETTING]
        self._report(f"{where} died ({cause}); restarting it, its episodes in flight "
                     f"(envs {dropped}) dropped")
        for env_id in self.groups[w]:
            self._drop(self._slots[env_id])
        self._start(w)

    def _on_dead_starting(self, w: int, where: str, cause: str) -> None:
        """Worker w died before its envs were built: retry a restart, or give up."""
        if self._restart_counts[w] == 0:
            self.close()
            raise PoolWorkerError(f"pool {where} died before its envs were built ({cause})")
        self._failed_tries[w] += 1
        if self._failed_tries[w] >= MAX_RESTART_TRIES:
            self.close()
            raise PoolWorkerError(f"pool {where} could not be restarted: it died "
                                  f"{self._failed_tries[w]} times in a row before its envs "
                                  f"were built (last: {cause})")
        self._report(f"{where} died while restarting ({cause}); trying again "
                     f"({self._failed_tries[w] + 1} of {MAX_RESTART_TRIES})")
        self._start(w)

    def _report(self, text: str) -> None:
        if self.on_event is not None:
            self.on_event(text)

    def _drop(self, slot: _Slot) -> None:
        """Forget the env's episode in flight (counted if it had started; with
        acting="workers" the pool holds none of its steps, so only the episode counts)."""
        if slot.state is not EnvState.RESETTING:
            self.dropped_episodes += 1
            self.dropped_steps += len(slot.traj)
        self._waiting.pop(slot.env_id, None)
        slot.obs, slot.traj, slot.state = None, _Trajectory(), EnvState.RESETTING

    def _stop_process(self, w: int, join_s: float) -> None:
        """Join worker w (killing it after ``join_s``) and close its pipe."""
        proc, conn = self._procs[w], self._conns[w]
        if proc is not None:
            proc.join(join_s)
            if proc.is_alive():
                proc.kill()
                proc.join()
        if conn is not None and not conn.closed:
            self._selector.unregister(conn)
            conn.close()


def _exit_cause(code: int | None) -> str:
    """How a worker process ended, in words."""
    if code is None:
        return "still running, killed"
    if code < 0:
        with contextlib.suppress(ValueError):
            return f"killed by signal {-code} ({signal.Signals(-code).name})"
        return f"killed by signal {-code}"
    return f"exit code {code}"


def _send_quietly(conn: Connection | None, message: tuple) -> None:
    """Send if the pipe is still there; a dead worker needs no message."""
    if conn is None or conn.closed:
        return
    try:
        _send(conn, message)
    except _PIPE_ERRORS:
        pass
