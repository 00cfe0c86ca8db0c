"""How much multi-directional reward a straight kick's distances allow at best.

    python -m benchmarks.multidir_bound [KICK] [--episodes 400] [--processes 2]

The multi-directional reward (paper V-E) is 100 (d0 - d)/d0 - 25 (1 - s/88) for a
desired ball end at distance d0; a kick that goes exactly in the desired direction
but only k < d0 far earns 100 k/d0.  This script kicks the straight kick KICK
(default the bundled ``ppo``) on held-out seeds and scores an *oracle* that aims
every one of those kicks exactly at a desired direction and distance drawn from the
evaluation band (-30..30 deg, 3..10 m), shortening it at will but never lengthening
it: the best mean reward a multi-directional kick with these distances could reach,
if turning the kick cost nothing.  It also prints what the same kicks score as they
are, i.e. kicked straight whatever is asked (``as_kicked_reward``: the floor a
multi-directional kick should beat), what they score kept in their own directions but cut
to the best length for each target (``distance_only_reward``: a kick that follows the
desired distance and does not aim), and the distance a kick would need to reach
every time for the mean reward to be 75 (the issue's target).
"""

from __future__ import annotations

import argparse

import numpy as np

from benchmarks.trained_kicks import kick_results
from kicklab.bounds import (
    TARGET,
    as_kicked_reward,
    distance_only_reward,
    needed_distance,
    oracle_reward,
)

FIRST_SEED = 900_000_000
DISTANCES = (3.0, 10.0)
DIRECTIONS = (-30.0, 30.0)
TURNS = (5.0, 10.0, 15.0, 20.0, 30.0)  #: free turns (deg) the bound is printed for


def main() -> None:
    """Print the oracle bound for the kick's distances."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("kick", nargs="?", default="ppo")
    ap.add_argument("--episodes", type=int, default=400)
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--first-seed", type=int, default=FIRST_SEED)
    args = ap.parse_args()
    rows = kick_results(args.kick, args.episodes, args.first_seed, args.processes)
    distance = np.array([r.distance for r in rows])
    stable = np.array([r.stable_cycles for r in rows])
    fell = np.array([r.fell for r in rows], dtype=bool)
    desired = np.linspace(*DISTANCES, 71)
    bound = oracle_reward(distance, stable, fell, desired)
    ends = np.array([r.ball_end[:2] for r in rows])
    grid = (np.linspace(*DIRECTIONS, 13), np.linspace(*DISTANCES, 15))
    as_kicked = as_kicked_reward(ends, stable, fell, *grid)
    kicked = np.array([r.direction_deg for r in rows])
    follows, *turns = (distance_only_reward(distance, kicked, stable, fell, *grid, a)
                       for a in (0.0, *TURNS))
    print(f"straight kick {args.kick}: {len(rows)} kicks, mean {distance.mean():.2f} m, "
          f"falls {100 * fell.mean():.1f}%")
    print(f"  oracle multidir reward (aimed exactly, {DISTANCES[0]:g}..{DISTANCES[1]:g} m): "
          f"{bound:.1f}")
    print(f"  the same kicks as they went, scored against {DIRECTIONS[0]:g}..{DIRECTIONS[1]:g}"
          f" deg x {DISTANCES[0]:g}..{DISTANCES[1]:g} m targets: {as_kicked:.1f}")
    print(f"  the same kicks in their own directions, each cut to the best length for every "
          f"target (follows the distance, does not aim): {follows:.1f}")
    print("  the same, each kick turned for free by up to " + ", ".join(
        f"{a:g} deg: {t:.1f}" for a, t in zip(TURNS, turns)))
    print(f"  a kick must reach {needed_distance():.2f} m every time for a mean reward of "
          f"{TARGET:g}")
    print(f"  the paper's ~8.5 m straight kick would allow "
          f"{100 * np.mean(np.minimum(8.5, desired) / desired):.1f}")


if __name__ == "__main__":
    main()
