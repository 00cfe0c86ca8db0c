"""Quality of a kick in the training scenario: distance, direction, falls.

    python benchmarks/kick_quality.py [--kick keyframe] [--episodes 100] [--robot naotoe]

Runs seeded episodes 0..N-1 of the straight task (the paper's 10 x 13 cm start
rectangle, stepping in place, trigger, kick, 88-cycle stability check, ball end
8 s later) and prints the statistics; the target for the bundled keyframe kick
is >= 2 m without a fall in >= 80 of 100 episodes.
"""

from __future__ import annotations

import argparse

import numpy as np

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.kicks import load_kick


def main() -> None:
    """Print the kick statistics."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kick", default="keyframe")
    ap.add_argument("--robot", default="naotoe")
    ap.add_argument("--episodes", type=int, default=100)
    args = ap.parse_args()
    env = make_env(args.robot, "straight")
    kick = load_kick(args.kick, args.robot)
    rows = [run_episode(env, kick, s) for s in range(args.episodes)]
    d = np.array([r.distance for r in rows])
    fell = np.array([r.fell for r in rows])
    good = int(np.sum((d >= 2.0) & ~fell))
    print(f"kick {args.kick}  robot {args.robot}  episodes {args.episodes}")
    print(f"ball distance: mean {d.mean():.2f} m, median {np.median(d):.2f}, "
          f"min {d.min():.2f}, max {d.max():.2f}")
    print(f"direction: mean {np.mean([r.direction_deg for r in rows]):.1f} deg, "
          f"std {np.std([r.direction_deg for r in rows]):.1f}")
    print(f"falls: {int(fell.sum())} of {args.episodes}")
    print(f">= 2 m without a fall: {good} of {args.episodes} (target >= 80%)")


if __name__ == "__main__":
    main()
