"""What the physics guard's striking-speed sample costs a control cycle.

    python benchmarks/impact_sampling.py [--episodes 10] [--kick keyframe]

``World.cycle`` samples, each cycle, the fastest robot point within 3 cm of the ball (one
``getClosestPoints`` and a link-velocity read per point found) for the guard's impact
rule.  Plays kick episodes and times, in the same cycles, one extra call of that sample
against the whole cycle (CPU time of one process): the sample's share of a cycle.
"""

from __future__ import annotations

import argparse
import time

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.kicks import load_kick


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--kick", default="keyframe")
    args = ap.parse_args()
    env = make_env("naotoe", "straight")
    world, kick = env.unwrapped.world, load_kick(args.kick, "naotoe")
    sample = {"s": 0.0, "n": 0}

    def hook(_info) -> None:
        t = time.process_time()
        world.striking_speed()
        sample["s"] += time.process_time() - t
        sample["n"] += 1

    t0 = time.process_time()
    for seed in range(args.episodes):
        run_episode(env, kick, seed, on_cycle=hook)
    total = time.process_time() - t0 - sample["s"]
    env.close()
    per_sample, per_cycle = sample["s"] / sample["n"], total / sample["n"]
    print(f"| cycles | {sample['n']:,} |\n| one striking-speed sample | {1e6 * per_sample:.1f} µs |"
          f"\n| one control cycle (with its own sample) | {1e6 * per_cycle:.1f} µs |"
          f"\n| the sample's share of a cycle | {100 * per_sample / per_cycle:.1f}% |")


if __name__ == "__main__":
    main()
