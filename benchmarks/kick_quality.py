"""Quality of a kick in the training scenario: distance, direction, falls.

    python benchmarks/kick_quality.py [--kick keyframe] [--episodes 100] [--robot naotoe]
        [--first-seed 1000] [--substeps 1 2 4]

Runs seeded episodes 0..N-1 of the straight task (the paper's 10 x 13 cm start
rectangle, stepping in place, trigger, kick, 88-cycle stability check, ball end
8 s later) at each listed physics substep count and prints the statistics
(seeds from ``--first-seed``; the keyframe tuner used seeds 0-15); the target
for the bundled keyframe kick is >= 2 m without a fall in >= 80 of 100 episodes.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.kicks import load_kick
from kicklab.world import PhysicsSettings


def report(robot: str, kick_ref: str, seeds: range, substeps: int) -> None:
    """Print the statistics of one kick at one physics substep count."""
    env = make_env(robot, "straight", physics=replace(PhysicsSettings(), substeps=substeps))
    kick = load_kick(kick_ref, robot)
    rows = [run_episode(env, kick, s) for s in seeds]
    env.close()
    n = len(rows)
    d = np.array([r.distance for r in rows])
    fell = np.array([r.fell for r in rows])
    good = int(np.sum((d >= 2.0) & ~fell))
    print(f"kick {kick_ref}  robot {robot}  substeps {substeps}  seeds {seeds.start}.."
          f"{seeds.stop - 1}")
    print(f"  ball distance: mean {d.mean():.2f} m, median {np.median(d):.2f}, "
          f"min {d.min():.2f}, max {d.max():.2f}")
    print(f"  direction: mean {np.mean([r.direction_deg for r in rows]):.1f} deg, "
          f"std {np.std([r.direction_deg for r in rows]):.1f}")
    print(f"  falls: {int(fell.sum())} of {n}")
    print(f"  >= 2 m without a fall: {good} of {n} (target >= 80%)", flush=True)


def main() -> None:
    """Print the kick statistics."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kick", default="keyframe")
    ap.add_argument("--robot", default="naotoe")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--substeps", type=int, nargs="+", default=[PhysicsSettings().substeps])
    args = ap.parse_args()
    seeds = range(args.first_seed, args.first_seed + args.episodes)
    for substeps in args.substeps:
        report(args.robot, args.kick, seeds, substeps)

if __name__ == "__main__":
    main()
