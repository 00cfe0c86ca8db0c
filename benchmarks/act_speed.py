"""Time of one ``PolicyKick.act`` (a trained kick's numpy forward pass) on real observations.

    python benchmarks/act_speed.py [--kick ppo] [--batches 5] [--calls 200]

Prints the best and the median time per call over ``--batches`` batches of ``--calls``
calls, on observations of one episode of the kick's own env.
"""

from __future__ import annotations

import argparse
import statistics
import time

from kicklab.env import make_env
from kicklab.kicks import load_kick


def main() -> None:
    """Parse the options, time the calls, print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kick", default="ppo")
    parser.add_argument("--batches", type=int, default=5)
    parser.add_argument("--calls", type=int, default=200)
    args = parser.parse_args()
    kick = load_kick(args.kick)
    env = make_env(kick.robot, kick.meta.get("task", "straight"))
    obs, _ = env.reset(seed=0)
    kick.reset(env.actions)
    per_call = []
    for _ in range(args.batches):
        t0 = time.perf_counter()
        for _ in range(args.calls):
            kick.act(obs, 0)
        per_call.append((time.perf_counter() - t0) / args.calls)
    env.close()
    print(f"{args.kick}: act() best {min(per_call) * 1e6:.1f} us, median "
          f"{statistics.median(per_call) * 1e6:.1f} us per call "
          f"({args.batches} batches of {args.calls})")


if __name__ == "__main__":
    main()
