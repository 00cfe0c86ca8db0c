"""What packing several envs into one process costs: episodes per CPU-second of k envs
stepped in turn (as a pool worker steps its envs) against one env alone.

    python -m benchmarks.env_packing [--envs 1 2 4] [--blocks 6] [--seconds 5] [--profile straight]

Table III's ideal rate is the sum of the workers' *single-env* episode rates, while a
worker of the 8-env pool over 2 workers steps 4 envs, each with its own physics client.
This measures, in one process, each env count for ``--seconds`` of CPU time per block,
the counts alternating block by block so that drift of the machine falls on all of them
alike; the actions are the ideal rate's (random, near the start pose).  A packing
efficiency below 1 is a ceiling on the async pool's ratio to the ideal that no protocol
change removes.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

from benchmarks.pool import ideal_action
from kicklab.env import make_env
from kicklab.profile import load_profile


def block_rate(envs: list[gym.Env], rng: np.random.Generator, seconds: float) -> float:
    """Episodes per CPU-second of ``envs`` stepped in turn, one step each per round."""
    done, t0 = 0, time.process_time()
    while time.process_time() - t0 < seconds:
        for env in envs:
            if env.step(ideal_action(rng, env.action_space))[2]:
                env.reset()
                done += 1
    return done / (time.process_time() - t0)


def packing_rates(env_kwargs: dict, counts: list[int], blocks: int,
                  seconds: float) -> dict[int, list[float]]:
    """Per env count, the episode rate of each block (CPU time of this process)."""
    envs = [make_env(**env_kwargs) for _ in range(max(counts))]
    for i, env in enumerate(envs):
        env.reset(seed=i)
    rng = np.random.default_rng(0)
    rates: dict[int, list[float]] = {k: [] for k in counts}
    try:
        for _ in range(blocks):
            for k in counts:
                rates[k].append(block_rate(envs[:k], rng, seconds))
    finally:
        for env in envs:
            env.close()
    return rates


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--envs", type=int, nargs="+", default=[1, 2, 4],
                    help="env counts to compare (1 is always added: the reference)")
    ap.add_argument("--blocks", type=int, default=6)
    ap.add_argument("--seconds", type=float, default=5.0, help="CPU seconds per block")
    ap.add_argument("--profile", default="straight")
    args = ap.parse_args()
    if min(args.envs) < 1 or args.blocks < 1 or args.seconds <= 0:
        ap.error("--envs and --blocks must be >= 1 and --seconds > 0")
    if 1 not in args.envs:
        args.envs = [1, *args.envs]
    rates = packing_rates(load_profile(args.profile).env_kwargs(), args.envs, args.blocks,
                          args.seconds)
    one = float(np.mean(rates[1]))
    print(f"profile {args.profile}, {args.blocks} blocks of {args.seconds:g} CPU-s per count")
    print("| envs in one process | episodes per CPU-s (mean ± sd over blocks) | of one env |")
    print("|---|---|---|")
    for k in args.envs:
        r = np.asarray(rates[k])
        print(f"| {k} | {r.mean():.2f} ± {r.std():.2f} | {r.mean() / one:.3f} |")


if __name__ == "__main__":
    main()
