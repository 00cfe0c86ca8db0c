"""Table III of the paper on this machine: PPO training throughput per env-pool kind.

    python benchmarks/pool.py [--minutes 3] [--envs 2 4 8] [--workers 2] [--profile straight]
                              [--pools async workers overlap sync subproc] [--rounds 1]

For each env count, trains the profile's PPO for the same wall time with
1. kicklab's async pool (``EnvPool(mode="async")``, ``workers`` processes), the learner
   computing the actions of whichever envs are ready,
2. the same async pool with the workers acting themselves (``acting="workers"``: a numpy
   copy of the policy in each worker, complete episodes sent back; pool "workers"), and
   the same again collecting the next rollout during each PPO update
   (``collect_during_update``, decoupled PPO; pool "overlap", not in the default set),
3. its synchronous twin (``mode="sync"``: lockstep over the same workers),
4. SB3's ``SubprocVecEnv`` (one process per env) with ``PPO.learn``,
and prints episodes completed, PPO updates done and the mean reward of the
last update.  The ideal rate is the sum of the workers' single-env episode
rates, measured with ``workers`` processes each stepping one env in a plain loop
with the policy the variants start from (the fresh network with the profile's
``init_std``, or the ``--init`` kick), so that its kicks fall and end as often as
the variants' do; the async pool's ratio to it is its efficiency.  (In earlier
versions the ideal loop acted with noise of std 0.05 around the start pose: 3x the falls of
std 0.02, and ~7% more episodes per second.)  Rollouts hold ``n_steps * envs``
transitions in every variant.
``--init KICK`` starts every variant from a trained kick file's weights (and normaliser),
as resumed training runs do: there PPO's ``target_kl`` ends most updates after a few
minibatches, where a fresh network runs all its epochs.
Two rates: over the whole wall time (PPO's updates included, during which no
variant collects), and over the time spent collecting rollouts only (kicklab:
metrics.csv's ``collect_s``; SB3: rollout start to rollout end), which is the
pool's own rate.  Back-to-back measurements of the ideal rate on this machine
differed by up to a third, so it is measured before and after every row and
each row's ratios use the mean of the two.
"""

from __future__ import annotations

import argparse
import functools
import multiprocessing as mp
import sys
import tempfile
import time
from typing import NamedTuple

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import SubprocVecEnv, VecMonitor, VecNormalize

from kicklab.env import make_env
from kicklab.errors import KicklabError
from kicklab.kickfile import load_policy_state
from kicklab.profile import Profile, load_profile
from kicklab.runs import RunFolder
from kicklab.training import (
    Normaliser,
    PolicySnapshot,
    build_model,
    pool_env,
    ppo_kwargs,
    train_run,
)
from kicklab.warmstart import check_init, kick_ref, load_obs_stats


def ideal_action(rng: np.random.Generator, space) -> np.ndarray:
    """The ideal rate's action: random, near the start pose."""
    return rng.normal(0, 0.05, space.shape).clip(-1, 1)


def start_policy(profile: Profile, env) -> PolicySnapshot:
    """The policy every variant starts from: the profile's fresh network (seeded like the
    runs) or its ``--init`` kick, with its normaliser."""
    model = build_model(profile, env.observation_space, env.action_space, profile.seed)
    norm = Normaliser(env.observation_space.shape[0], profile.normalize_obs)
    if profile.init:
        tensors, meta = check_init(profile)
        load_policy_state(model, tensors, meta)
        load_obs_stats(norm.rms, tensors)
    return PolicySnapshot.of(model, norm)


def _single_env_rate(args: tuple[Profile, float, int]) -> float:
    """Episodes per second of one env stepped in a plain loop by the start policy (the
    variants' own actions, so the same share of kicks fall and end early)."""
    profile, seconds, seed = args
    env = make_env(**profile.env_kwargs())
    policy = start_policy(profile, env)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        action = policy.act(obs[None], rng.standard_normal((1, *env.action_space.shape)))[0]
        obs, _, terminated, truncated, _ = env.step(action[0].clip(-1, 1))
        if terminated or truncated:
            obs, _ = env.reset()
            n += 1
    env.close()
    return n / (time.perf_counter() - t0)


def ideal_rate(profile: Profile, workers: int, seconds: float) -> float:
    """Sum of the episode rates of ``workers`` processes stepping one env each, side by side."""
    jobs = [(profile, seconds, i) for i in range(workers)]
    with mp.get_context("forkserver").Pool(workers) as pool:
        return float(sum(pool.map(_single_env_rate, jobs)))


class Row(NamedTuple):
    """One variant's run: what it did in its wall time."""

    episodes: int
    updates: int
    reward: float  # mean reward of the last update's episodes
    collect_s: float  # seconds spent collecting rollouts
    wall_s: float  # seconds from the first rollout's start to the end of the last update


def run_pool(profile: Profile, mode: str, minutes: float, acting: str = "learner",
             overlap: bool = False) -> Row:
    """kicklab's PPO on the pool in ``mode`` (its wall time includes the workers' start);
    ``overlap`` collects the next rollout during each update (``collect_during_update``)."""
    with tempfile.TemporaryDirectory() as root:
        p = profile.with_overrides(hours=minutes / 60.0, checkpoint_minutes=1e6, acting=acting,
                                   collect_during_update=overlap)
        run = RunFolder.create(root, f"bench-{mode}", p, "benchmarks/pool.py")
        train_run(run, pool_mode=mode)
        rows = run.metrics()
    if not rows:
        return Row(0, 0, float("nan"), float("nan"), float("nan"))
    return Row(int(rows[-1]["episodes"]), int(rows[-1]["update"]), rows[-1]["mean_reward"],
               sum(r["collect_s"] for r in rows), rows[-1]["wall_s"])


class _WallClock(BaseCallback):
    """Counts finished episodes, updates and the time spent collecting rollouts; stops SB3's
    learn after a wall time."""

    def __init__(self, seconds: float) -> None:
        super().__init__()
        self.seconds, self.episodes, self.updates, self.rewards = seconds, 0, 0, []
        self.t0 = self.t_rollout = time.monotonic()
        self.collect_s = 0.0

    def _on_rollout_start(self) -> None:
        self.t_rollout = time.monotonic()

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            if "episode" in info:
                self.episodes += 1
                self.rewards.append(info["episode"]["r"])
        return time.monotonic() - self.t0 < self.seconds

    def _on_rollout_end(self) -> None:
        self.updates += 1
        self.collect_s += time.monotonic() - self.t_rollout


def run_subproc(profile: Profile, minutes: float) -> Row:
    """SB3 PPO on SubprocVecEnv (its wall time is ``learn``'s: the envs were built before)."""
    fns = [functools.partial(pool_env, profile.env_kwargs(), profile.base_kick, i)
           for i in range(profile.envs)]
    venv = VecMonitor(SubprocVecEnv(fns, start_method="forkserver"))
    if profile.normalize_obs:
        venv = VecNormalize(venv, norm_reward=False)
    venv.seed(profile.seed)
    kwargs = {**ppo_kwargs(profile, profile.seed), "n_steps": profile.n_steps}  # SB3: per env
    model = PPO("MlpPolicy", venv, **kwargs)
    if profile.init:
        _start_from_kick(profile, model, venv)
    cb = _WallClock(minutes * 60.0)
    model.learn(total_timesteps=10 ** 9, callback=cb)
    # the rollout the wall clock cut never reaches on_rollout_end: it is no update, but its
    # episodes were counted, so its time counts as collecting
    end = time.monotonic()
    venv.close()
    last = cb.rewards[-max(1, profile.rollout_steps // 18):]
    return Row(cb.episodes, cb.updates, float(np.mean(last)) if last else float("nan"),
               cb.collect_s + (end - cb.t_rollout), end - cb.t0)


def _start_from_kick(profile: Profile, model: PPO, venv) -> None:
    """Load the profile's init kick file into SB3's model and VecNormalize, as train_run does."""
    tensors, meta = check_init(profile)
    load_policy_state(model, tensors, meta)
    if isinstance(venv, VecNormalize):
        load_obs_stats(venv.obs_rms, tensors)


def _check_init(profile: Profile) -> None:
    """Exit with a one-line error unless ``--init`` is empty or a plain trained kick file for
    the profile's robot (cloning a keyframe kick would take part of each row's wall time)."""
    if not profile.init:
        return
    try:
        keyframe = kick_ref(profile.init).suffix == ".toml"
        residual = not keyframe and "base" in check_init(profile)[1]
    except KicklabError as e:
        sys.exit(f"error: {e}")
    if keyframe:
        sys.exit("error: --init takes a trained kick file (cloning a keyframe kick would take "
                 "part of each row's wall time)")
    if residual:
        sys.exit(f"error: --init {profile.init} is a residual kick (its base kick plays inside "
                 "the envs); this benchmark takes a plain trained kick")


def main() -> None:
    """Print the throughput table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--minutes", type=float, default=3.0)
    ap.add_argument("--envs", type=int, nargs="+", default=[2, 4, 8])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--profile", default="straight")
    ap.add_argument("--n-steps", type=int, default=None, help="override the profile's n_steps")
    ap.add_argument("--ideal-seconds", type=float, default=30.0,
                    help="length of each ideal-rate measurement")
    ap.add_argument("--init", default="",
                    help="start every variant from this trained kick file (default: a fresh "
                    "network; a keyframe kick's cloning would take part of the wall time)")
    ap.add_argument("--pools", nargs="+", default=["async", "workers", "sync", "subproc"],
                    choices=["async", "workers", "overlap", "sync", "subproc"])
    ap.add_argument("--rounds", type=int, default=1,
                    help="repeat every row this many times, interleaved, and print the mean "
                    "ratios (the machine's speed drifts within minutes)")
    args = ap.parse_args()
    base = load_profile(args.profile).with_overrides(workers=args.workers, n_steps=args.n_steps,
                                                     init=args.init)
    _check_init(base)
    print(f"profile {args.profile}, {args.minutes:g} min per row, {args.workers} workers; "
          f"ideal rate = sum of {args.workers} single-env rates, measured before and after each "
          f"row (the machine's speed drifts)")
    print("| envs | pool | episodes | episodes/s | ideal before, after | of ideal "
          "| collecting: episodes/s | of ideal | PPO updates | last mean reward |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    ideal = ideal_rate(base, args.workers, args.ideal_seconds)
    ratios: dict[tuple[int, str], list[tuple[float, float]]] = {}
    for _ in range(args.rounds):
        for n in args.envs:
            for label, fn in _variants(base.with_overrides(envs=n), args.minutes, args.pools):
                r = fn()
                after = ideal_rate(base, args.workers, args.ideal_seconds)
                both = (ideal + after) / 2
                rate = r.episodes / max(r.wall_s, 1e-9)
                busy = r.episodes / max(r.collect_s, 1e-9)
                print(f"| {n} | {label} | {r.episodes} | {rate:.1f} | {ideal:.1f}, {after:.1f} "
                      f"| {rate / both:.2f} | {busy:.1f} | {busy / both:.2f} | {r.updates} "
                      f"| {r.reward:.3f} |", flush=True)
                ratios.setdefault((n, label), []).append((rate / both, busy / both))
                ideal = after
    if args.rounds > 1:
        _print_summary(ratios)


def _variants(p: Profile, minutes: float, pools: list[str]) -> list[tuple[str, object]]:
    """(label, run) of each requested pool kind, for the profile ``p``."""
    variants = {"async": ("kicklab async", lambda: run_pool(p, "async", minutes)),
                "workers": ("kicklab async, workers act",
                            lambda: run_pool(p, "async", minutes, "workers")),
                "overlap": ("kicklab async, workers act, collecting during the update",
                            lambda: run_pool(p, "async", minutes, "workers", overlap=True)),
                "sync": ("kicklab sync", lambda: run_pool(p, "sync", minutes)),
                "subproc": ("SB3 SubprocVecEnv", lambda: run_subproc(p, minutes))}
    return [variants[k] for k in pools]


def _print_summary(ratios: dict[tuple[int, str], list[tuple[float, float]]]) -> None:
    """Per env count and pool, the mean and spread of its rows' ratios over the rounds."""
    print("\n| envs | pool | rounds | of ideal: mean (min-max) | collecting: mean (min-max) |")
    print("|---|---|---|---|---|")
    for (n, label), rows in ratios.items():
        whole, busy = np.array(rows).T
        print(f"| {n} | {label} | {len(rows)} | {whole.mean():.2f} ({whole.min():.2f}-"
              f"{whole.max():.2f}) | {busy.mean():.2f} ({busy.min():.2f}-{busy.max():.2f}) |")


if __name__ == "__main__":
    main()
