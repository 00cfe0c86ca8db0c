"""PPO on the kick task, with rollouts collected by the async env pool.

``train_run`` reads top to bottom: build the pool and the SB3 ``PPO`` model,
then per update *collect* complete episodes from whichever envs are ready,
turn them into a rollout buffer (per-episode *advantages*), *update* with SB3's
own ``PPO.train``, and *log* a metrics row; a checkpoint and the kick file are
written every ``checkpoint_minutes`` and at the end.  Ctrl-C (SIGINT) or
SIGTERM stops after the current phase with a checkpoint and the kick saved.

Only real, complete transitions enter a rollout; the observation normaliser
sees only real observations; ``num_timesteps`` counts real transitions.
The pool acts with ``Actor``, a copy of the policy refreshed after every
update; with the profile's ``acting = "workers"`` the pool's workers get that
copy (a ``PolicySnapshot``) at the start of each rollout and act themselves.
With ``collect_during_update`` (off by default) the next rollout is collected
while PPO updates on the last one, so the workers do not idle through the
update; that rollout's early transitions come from the policy one update behind
(acting in the workers, the pool sends them the new policy when the update ends,
``EnvPool.collect``'s ``latest``).  Such a rollout is
*decoupled* before the update (``decouple_behaviour``): PPO's clip and
``target_kl`` are centred on the current policy, and each advantage is weighted
by the current over the behaviour policy's probability.  (Keeping the older
policy's log-probabilities as PPO's centre, which the current policy is already
~target_kl away from, stalled learning; BENCHMARKS.md.)  Episodes still in
flight when a rollout is complete continue into the next one, keeping their
log-probabilities.  Values are recomputed with the current value net before the
advantages.  Every update logs
``behaviour_kl``, an estimate of KL(behaviour || current) over its rollout.

The first checkpoint is written after the first update, so a run that crashes early can be
resumed.  Every worker death and restart goes to ``train.log`` with its cause; a pool that
cannot go on (an env that raises, a worker that cannot be restarted) ends the run with the
checkpoint and the kick saved, the reason in ``train.log``, and a ``KicklabError``.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import logging
import math
import signal
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.logger import configure
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecEnv

from kicklab.env import make_env
from kicklab.errors import KicklabError
from kicklab.kickfile import (  # OBS_*: one normalisation for training and kick files
    OBS_CLIP,
    OBS_EPS,
    policy_state,
)
from kicklab.mlp import NumpyMLP, gaussian_log_prob
from kicklab.pool import CollectStopped, EnvPool, Episode, PoolWorkerError
from kicklab.profile import Profile
from kicklab.runs import Checkpoint, RunFolder

LEARNER_THREADS = 1
#: floor of the normaliser's variance: observations that barely move while the stats are
#: gathered (an arm joint, a sensor at rest: std 2e-4) would otherwise turn tiny later
#: deviations into +-10 inputs; a cloned keyframe kick then acted at random on new seeds
MIN_VAR = 1e-4
LOSS_KEYS = ("policy_gradient_loss", "value_loss", "entropy_loss", "approx_kl", "clip_fraction",
             "std")


class Interrupted(Exception):
    """Raised inside collection when a stop was requested (Ctrl-C or SIGTERM)."""


@dataclass
class UpdateStats:
    """One row of metrics.csv: the state of training after a PPO update."""

    update: int
    steps: int
    episodes: int
    wall_s: float
    episodes_per_s: float
    mean_reward: float
    mean_distance: float
    falls_per_100: float
    rollout_steps: int
    dropped_episodes: int
    restarts: int
    losses: dict[str, float] = field(default_factory=dict)
    collect_s: float = math.nan  # wall time the pool took to collect this update's rollout
    update_s: float = math.nan  # wall time of the advantages, PPO's update and the actor sync
    behaviour_kl: float = math.nan  # KL(behaviour || current policy) over the rollout, estimated
    invalid_per_100: float = math.nan  # episodes the physics guard rejected (no reward paid)

    def row(self) -> dict[str, float]:
        """Flat dict for the CSV."""
        out = {k: v for k, v in asdict(self).items() if k != "losses"}
        out.update({k: self.losses.get(k, math.nan) for k in LOSS_KEYS})
        return out


@dataclass
class TrainResult:
    """How a run ended."""

    run: RunFolder
    stats: UpdateStats | None
    interrupted: bool


class _PoolSpaces(VecEnv):
    """The pool's spaces in the VecEnv shape SB3's constructor wants; stepping goes through
    ``EnvPool.collect`` instead, so the VecEnv stepping methods are not available."""

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Box) -> None:
        super().__init__(1, observation_space, action_space)

    def _unavailable(self, *_args, **_kwargs):
        raise RuntimeError("kicklab's PPO collects rollouts with EnvPool.collect")

    def get_attr(self, attr_name: str, indices=None) -> list:
        """No env attributes live here (SB3 asks for ``render_mode``)."""
        return [None]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        """The pool's envs are plain KickEnvs."""
        return [False]

    def close(self) -> None:
        """Nothing to close; the pool owns the envs."""

    reset = step_async = step_wait = set_attr = env_method = _unavailable


def training_env(env_kwargs: dict, base_kick: str | None = None):
    """The env a run trains in: ``make_env(**env_kwargs)``, wrapped so that each action is
    added to ``base_kick``'s (a kick name or file) for a residual run."""
    env = make_env(**env_kwargs)
    if base_kick is None:
        return env
    from kicklab.kicks import load_kick
    from kicklab.kicks.residual import ResidualEnv

    return ResidualEnv(env, load_kick(base_kick, env_kwargs.get("robot", "naotoe")))


def pool_env(env_kwargs: dict, base_kick: str | None, env_id: int):
    """Build env ``env_id`` of the pool (module level, so it pickles to the workers)."""
    return training_env(env_kwargs, base_kick)


def ppo_kwargs(profile: Profile, seed: int) -> dict:
    """SB3 PPO's arguments from a profile (batch size converted in ``Profile``)."""
    net = list(profile.net_arch)
    return {"learning_rate": profile.learning_rate, "n_steps": profile.rollout_steps,
            "batch_size": profile.batch_size, "n_epochs": profile.n_epochs,
            "gamma": profile.gamma, "gae_lambda": profile.gae_lambda,
            "clip_range": profile.clip_range, "ent_coef": profile.ent_coef,
            "vf_coef": profile.vf_coef, "max_grad_norm": profile.max_grad_norm,
            "target_kl": profile.target_kl, "seed": seed,
            "device": "cpu",
            "policy_kwargs": {"net_arch": {"pi": net, "vf": net}, "activation_fn": torch.nn.Tanh,
                              "log_std_init": math.log(profile.init_std)}}


def build_model(profile: Profile, observation_space, action_space, seed: int) -> PPO:
    """SB3 PPO with the profile's hyperparameters, for rollouts from the pool."""
    model = PPO("MlpPolicy", _PoolSpaces(observation_space, action_space),
                **ppo_kwargs(profile, seed))
    model.set_logger(configure(None, []))
    return model


class Normaliser:
    """Running mean/std of real observations (SB3's RunningMeanStd), clipped like VecNormalize."""

    def __init__(self, size: int, enabled: bool) -> None:
        self.rms = RunningMeanStd(shape=(size,))
        self.enabled = enabled

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if not self.enabled:
            return obs.astype(np.float32)
        z = (obs - self.rms.mean) / np.sqrt(self.var() + OBS_EPS)
        return np.clip(z, -OBS_CLIP, OBS_CLIP).astype(np.float32)

    def var(self) -> np.ndarray:
        """The variance used: the running one, floored at ``MIN_VAR``."""
        return np.maximum(self.rms.var, MIN_VAR)

    def update(self, episodes: list[Episode]) -> None:
        """Add the real observations of these episodes."""
        if self.enabled and episodes:
            self.rms.update(np.concatenate([e.obs for e in episodes]))

    def stats(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(mean, var), or None when normalisation is off."""
        return (self.rms.mean.copy(), self.var()) if self.enabled else None


@dataclass(frozen=True)
class PolicySnapshot:
    """The behaviour policy at one moment, numpy only and picklable: the normaliser, the
    actor network and its log std.  ``act`` is what a pool with ``acting="workers"`` runs in
    its workers; the learner-side ``Actor`` acts through it too."""

    norm: Normaliser
    mean_net: NumpyMLP
    log_std: np.ndarray

    @classmethod
    def of(cls, model: PPO, norm: Normaliser) -> PolicySnapshot:
        """A copy of the learner's current policy and normaliser."""
        tensors = policy_state(model)
        mean_net = NumpyMLP.actor(tensors, model.policy.activation_fn.__name__.lower())
        return cls(copy.deepcopy(norm), mean_net,
                   tensors["log_std"].numpy().astype(np.float64))

    def act(self, obs: np.ndarray, noise: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Actions mean + std * noise for the observations; keeps what PPO needs."""
        nobs = self.norm(obs)
        mean = self.mean_net(nobs)
        actions = (mean + np.exp(self.log_std) * noise).astype(np.float32)
        log_prob = gaussian_log_prob(actions, mean, self.log_std).astype(np.float32)
        return actions, {"nobs": nobs, "log_prob": log_prob}


class Actor:
    """The behaviour policy the pool acts with: a ``PolicySnapshot`` of the learner's,
    replaced under a lock after each update, so that collection can run while PPO
    updates.  Acting in the learner, the noise comes from torch's RNG, which checkpoints
    save; a pool whose workers act gets the snapshot and draws the noise per env."""

    def __init__(self, model: PPO, norm: Normaliser, stop: Callable[[], bool]) -> None:
        self.stop = stop
        self.lock = threading.Lock()
        self.policy = PolicySnapshot.of(model, norm)

    def __call__(self, obs: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Sample actions for a batch of ready envs; keep what PPO needs for them."""
        if self.stop():
            raise Interrupted
        with self.lock:
            noise = torch.randn((len(obs), len(self.policy.log_std)), dtype=torch.float64)
            return self.policy.act(obs, noise.numpy())

    def snapshot(self) -> PolicySnapshot:
        """The policy to send to workers that act themselves."""
        with self.lock:
            return self.policy

    def sync(self, model: PPO, norm: Normaliser) -> None:
        """Act with the learner's current weights and normaliser from now on."""
        policy = PolicySnapshot.of(model, norm)
        with self.lock:
            self.policy = policy


def episodes_to_buffer(model: PPO, episodes: list[Episode]) -> RolloutBuffer:
    """A rollout buffer of these complete episodes, back to back, with per-episode GAE."""
    obs = np.concatenate([e.extras["nobs"] for e in episodes])
    n = len(obs)
    buf = RolloutBuffer(n, model.observation_space, model.action_space, device="cpu",
                        gae_lambda=model.gae_lambda, gamma=model.gamma, n_envs=1)
    starts = np.zeros(n, np.float32)
    starts[np.cumsum([0] + [len(e) for e in episodes[:-1]])] = 1.0
    with torch.no_grad():
        values = model.policy.predict_values(torch.as_tensor(obs)).numpy().ravel()
    buf.observations[:, 0] = obs
    buf.actions[:, 0] = np.concatenate([e.actions for e in episodes])
    buf.rewards[:, 0] = _rewards(model, episodes)
    buf.episode_starts[:, 0] = starts
    buf.values[:, 0] = values
    buf.log_probs[:, 0] = np.concatenate([e.extras["log_prob"] for e in episodes])
    buf.pos, buf.full = n, True
    buf.compute_returns_and_advantage(torch.zeros(1), np.ones(1, dtype=bool))
    return buf


MAX_BEHAVIOUR_WEIGHT = 2.0
"""Cap on the current/behaviour probability ratio that weights a stale transition's advantage
(a rare large ratio would otherwise dominate its minibatch)."""


def behaviour_log_ratio(model: PPO, buffer: RolloutBuffer) -> np.ndarray:
    """log pi_behaviour - log pi_current of each transition in ``buffer`` (0 where the
    current policy collected it)."""
    obs = torch.as_tensor(buffer.observations[:, 0])
    actions = torch.as_tensor(buffer.actions[:, 0])
    with torch.no_grad():
        _, current, _ = model.policy.evaluate_actions(obs, actions)
    return buffer.log_probs[:, 0] - current.numpy()


def decouple_behaviour(buffer: RolloutBuffer, log_ratio: np.ndarray) -> None:
    """Decoupled PPO (Hilton et al. 2021, "Batch size-invariance for policy optimization"):
    centre PPO's clip on the current policy by making it the buffer's old policy, and weight
    each advantage by pi_current / pi_behaviour (capped at ``MAX_BEHAVIOUR_WEIGHT``).  PPO's
    clipped term is linear in the advantage, so that weight is the importance weight of a
    transition an older policy collected.  The returns (the value net's targets) stay."""
    weight = np.minimum(np.exp(-log_ratio), MAX_BEHAVIOUR_WEIGHT)
    buffer.log_probs[:, 0] -= log_ratio
    buffer.advantages[:, 0] *= weight


def _rewards(model: PPO, episodes: list[Episode]) -> np.ndarray:
    """Rewards, with a truncated episode's last reward bootstrapped from its final value."""
    rewards = [e.rewards.astype(np.float32).copy() for e in episodes]
    for r, e in zip(rewards, episodes):
        if e.truncated and not e.terminated:
            final = torch.as_tensor(e.extras["nobs"][-1:])
            with torch.no_grad():
                r[-1] += model.gamma * float(model.policy.predict_values(final))
    return np.concatenate(rewards)


def update(model: PPO, buffer: RolloutBuffer, steps_total: int, steps_budget: int) -> dict:
    """One PPO update (SB3's ``train``) on ``buffer``; the logged losses."""
    model.rollout_buffer = buffer
    model.num_timesteps = steps_total
    model._update_current_progress_remaining(steps_total, max(steps_budget, steps_total))
    model.train()
    values = model.logger.name_to_value
    out = {k: float(values.get(f"train/{k}", math.nan)) for k in LOSS_KEYS}
    model.logger.dump(steps_total)
    return out


def episode_summary(episodes: list[Episode]) -> tuple[float, float, float, float]:
    """(mean reward, mean kick distance, falls per 100, invalid per 100) of complete
    episodes; the distance leaves out the episodes the physics guard rejected."""
    rewards = [float(e.rewards.sum()) for e in episodes]
    invalid = [e.info.get("invalid") is not None for e in episodes]
    dist = [math.nan if bad else float(e.info.get("distance", math.nan))
            for e, bad in zip(episodes, invalid)]
    falls = [bool(e.info.get("fell", False)) for e in episodes]
    mean_dist = float(np.nanmean(dist)) if not all(np.isnan(dist)) else math.nan
    return (float(np.mean(rewards)), mean_dist, 100.0 * float(np.mean(falls)),
            100.0 * float(np.mean(invalid)))


@contextlib.contextmanager
def stop_requests() -> Iterator[Callable[[], bool]]:
    """Turn SIGINT and SIGTERM into a flag the loop polls; handlers restored on exit."""
    flag = {"stop": False}

    def handler(signum, frame):
        flag["stop"] = True

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield lambda: flag["stop"]
    finally:
        for s, h in old.items():
            signal.signal(s, h)


class Budget:
    """When to stop: a number of real transitions, or wall hours (which win when given)."""

    def __init__(self, profile: Profile, start_steps: int, start_wall: float) -> None:
        self.steps, self.hours = profile.steps, profile.hours
        self.start_steps, self.start_wall = start_steps, start_wall

    def done(self, steps: int, wall_s: float) -> bool:
        """True when the budget is used up."""
        if self.hours:
            return wall_s >= self.hours * 3600.0
        return steps >= self.steps

    def eta_s(self, steps: int, wall_s: float) -> float:
        """Seconds left, estimated from the rate so far."""
        if self.hours:
            return max(0.0, self.hours * 3600.0 - wall_s)
        rate = (steps - self.start_steps) / max(wall_s - self.start_wall, 1e-9)
        return max(0.0, (self.steps - steps) / rate) if rate > 0 else math.inf

    def describe(self, steps: int, wall_s: float) -> str:
        """What has been spent, in words: "512 of 512 steps" or "2.00 of 2.00 hours"."""
        if self.hours:
            return f"{wall_s / 3600.0:.2f} of {self.hours:g} hours"
        return f"{steps:,} of {self.steps:,} steps"


def check_budget_left(run: RunFolder, profile: Profile) -> None:
    """A ``KicklabError`` if resuming ``run`` under ``profile`` would train nothing: its last
    checkpoint has spent the budget already."""
    spent = run.spent()
    budget = Budget(profile, 0, 0.0)
    if spent is not None and budget.done(*spent):
        raise KicklabError(f"--resume {run.path}: the run has spent its budget "
                           f"({budget.describe(*spent)}); give a larger "
                           "--steps or --hours to go on")


def open_pool(profile: Profile, seed: int, mode: str = "async",
              on_event: Callable[[str], None] | None = None) -> EnvPool:
    """The profile's env pool; the lockstep twin ("sync") always acts in the learner.
    ``on_event`` hears of worker deaths and restarts."""
    env_fn = functools.partial(pool_env, profile.env_kwargs(), profile.base_kick)
    if mode == "sync":
        return EnvPool(env_fn, profile.envs, profile.workers, seed=seed, mode=mode,
                       on_event=on_event)
    return EnvPool(env_fn, profile.envs, profile.workers, seed=seed, mode=mode,
                   acting=profile.acting, noise_hold=profile.noise_hold, on_event=on_event)


def train_run(run: RunFolder, on_update: Callable[[UpdateStats, float], None] | None = None,
              log: logging.Logger | None = None, pool_mode: str = "async") -> TrainResult:
    """Train (or resume) the run in ``run``; returns when the budget is spent or on a stop.

    ``pool_mode`` "sync" steps the envs in lockstep (the pool's twin, for benchmarks).
    """
    profile = run.profile()
    log = log or run.logger()
    # one learner thread: the workers own the cores, and two torch threads contending with
    # them made an update 30x slower (Adam's sqrt spin-waiting) on this 2-core machine
    torch.set_num_threads(LEARNER_THREADS)
    ckpt = run.latest_checkpoint()
    pool_seed = profile.seed * 1_000_003 + (ckpt.update if ckpt else 0)
    try:
        pool = open_pool(profile, pool_seed, pool_mode, on_event=log.warning)
    except PoolWorkerError as e:
        log.error("the env pool did not start: %s", e)
        raise KicklabError(f"the env pool did not start: {_first_line(e)} (details in "
                           f"{run.path / 'train.log'})") from None
    with pool, stop_requests() as stop:
        model = build_model(profile, pool.observation_space, pool.action_space, profile.seed)
        norm = Normaliser(pool.observation_space.shape[0], profile.normalize_obs)
        state = run.start_state(model, norm, ckpt, log)
        return _loop(run, profile, pool, model, norm, state, stop, on_update, log)


def _loop(run, profile, pool, model, norm, state: Checkpoint, stop, on_update, log) -> TrainResult:
    budget = Budget(profile, state.steps, state.wall_s)
    t0, stats, failure = time.monotonic() - state.wall_s, None, None
    last_ckpt = -math.inf  # the first update checkpoints at once: an early crash resumes
    finishing = threading.Event()
    actor = Actor(model, norm, lambda: stop() or finishing.is_set())
    # the collector thread sets torch's thread count itself: without that its policy calls ran
    # ~5x slower (258 vs 50 us a forward pass) though torch.get_num_threads() said 1 there
    with ThreadPoolExecutor(1, thread_name_prefix="collect", initializer=torch.set_num_threads,
                            initargs=(LEARNER_THREADS,)) as collector:
        collect = functools.partial(collector.submit, _timed_collect, pool, actor,
                                    profile.rollout_steps)
        pending = collect()
        while not budget.done(state.steps, time.monotonic() - t0) and not stop():
            try:
                episodes, collect_s = pending.result()  # collect
            except Interrupted:
                break
            except PoolWorkerError as e:
                failure = e
                break
            pending, stats = _update_once(state, episodes, collect_s, profile, pool, model,
                                          norm, actor, collect, t0)
            run.append_metrics(stats)  # log
            log.info("update %d: %s", stats.update, stats.row())
            if on_update:
                on_update(stats, budget.eta_s(state.steps, state.wall_s))
            if time.monotonic() - last_ckpt >= profile.checkpoint_minutes * 60.0:
                run.save(model, norm, state, stats)
                last_ckpt = time.monotonic()
        finishing.set()  # a rollout still being collected is dropped
        with contextlib.suppress(Interrupted, PoolWorkerError):
            pending.result()
    state.wall_s = time.monotonic() - t0
    run.save(model, norm, state, stats)
    if failure is not None:
        _fail(run, state, failure, log)
    interrupted = stop()
    log.info("%s after %d updates, %d steps", "stopped" if interrupted else "finished",
             state.update, state.steps)
    return TrainResult(run, stats, interrupted)


def _update_once(state: Checkpoint, episodes: list[Episode], collect_s: float,
                 profile: Profile, pool: EnvPool, model: PPO, norm: Normaliser, actor: Actor,
                 collect: Callable, t0: float):
    """Advantages and one PPO update on a collected rollout, the next collection started
    (during the update with ``collect_during_update``, else after it); (pending, stats)."""
    t_update = time.monotonic()
    norm.update(episodes)
    buffer = episodes_to_buffer(model, episodes)  # advantages
    log_ratio = behaviour_log_ratio(model, buffer)
    state.steps += buffer.buffer_size
    state.episodes += len(episodes)
    pending = None
    if profile.collect_during_update:  # this rollout is one update behind; the next
        decouple_behaviour(buffer, log_ratio)  # starts by the policy before this update
        pending = collect()
    losses = update(model, buffer, state.steps, profile.steps or state.steps)  # update
    actor.sync(model, norm)
    update_s = time.monotonic() - t_update
    if pending is None:
        pending = collect()
    state.update += 1
    state.wall_s = time.monotonic() - t0
    return pending, _stats(state, episodes, pool, losses, buffer.buffer_size, collect_s,
                           update_s, float(log_ratio.mean()))


def _fail(run: RunFolder, state: Checkpoint, failure: PoolWorkerError,
          log: logging.Logger) -> None:
    """End a run whose pool cannot go on: the reason in train.log, one line for the user."""
    log.error("training stopped at update %d: the env pool cannot go on: %s",
              state.update, failure)
    raise KicklabError(f"training stopped at update {state.update}: {_first_line(failure)}; "
                       f"checkpoint and kick saved (details in {run.path / 'train.log'}); "
                       f"go on with --resume {run.path}")


def _first_line(error: Exception) -> str:
    return str(error).strip().splitlines()[0].rstrip(":")


def _timed_collect(pool: EnvPool, actor: Actor, min_steps: int) -> tuple[list[Episode], float]:
    """``pool.collect`` and the wall time it took."""
    t = time.monotonic()
    if pool.acting == "workers":
        try:
            episodes = pool.collect(actor.snapshot(), min_steps, stop=actor.stop,
                                    latest=actor.snapshot)
        except CollectStopped:
            raise Interrupted from None
    else:
        episodes = pool.collect(actor, min_steps)
    return episodes, time.monotonic() - t


def _stats(state: Checkpoint, episodes: list[Episode], pool: EnvPool, losses: dict,
           rollout: int, collect_s: float, update_s: float, behaviour_kl: float) -> UpdateStats:
    reward, distance, falls, invalid = episode_summary(episodes)
    pool_stats = pool.stats()
    return UpdateStats(state.update, state.steps, state.episodes, state.wall_s,
                       state.episodes / max(state.wall_s, 1e-9), reward, distance, falls, rollout,
                       int(pool_stats.get("dropped_episodes", 0)),
                       int(pool_stats.get("restarts", 0)), losses, collect_s, update_s,
                       behaviour_kl, invalid)
