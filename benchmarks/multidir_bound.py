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

from benchmarks.trained_kicks import kick_robot_task, kick_rows_parallel
from kicklab.rewards import MULTIDIR_WEIGHTS, fall_term

FIRST_SEED = 900_000_000
DISTANCES = (3.0, 10.0)
DIRECTIONS = (-30.0, 30.0)
TARGET = 75.0
TURNS = (5.0, 10.0, 15.0, 20.0, 30.0)  #: free turns (deg) the bound is printed for


def oracle_reward(distance: np.ndarray, stable: np.ndarray, fell: np.ndarray,
                  desired: np.ndarray) -> float:
    """Mean reward when each kick is aimed exactly and cut to at most each desired distance.

    A kick that fell gets only the fall term (the profiles give no distance credit on a fall).
    """
    reach = np.minimum(distance[:, None], desired[None, :]) / desired[None, :]
    return _mean_reward(reach, stable, fell)


def as_kicked_reward(ends: np.ndarray, stable: np.ndarray, fell: np.ndarray,
                     directions_deg: np.ndarray, desired: np.ndarray) -> float:
    """Mean reward of the kicks as they went (ball ends ``ends``, n x 2) against every desired
    (direction, distance) pair of the grid; a fall gets only its fall term."""
    th = np.radians(directions_deg)
    tx = (desired[None, :] * np.cos(th[:, None])).ravel()
    ty = (desired[None, :] * np.sin(th[:, None])).ravel()
    d0 = np.broadcast_to(desired[None, :], (len(th), len(desired))).ravel()
    miss = np.hypot(ends[:, 0:1] - tx[None, :], ends[:, 1:2] - ty[None, :])
    return _mean_reward((d0[None, :] - miss) / d0[None, :], stable, fell)


def distance_only_reward(distance: np.ndarray, kicked_deg: np.ndarray, stable: np.ndarray,
                         fell: np.ndarray, directions_deg: np.ndarray,
                         desired: np.ndarray, max_turn_deg: float = 0.0) -> float:
    """Mean reward when each kick keeps its own direction but its length is chosen at will
    (never longer than it went) for every desired (direction, distance) of the grid: what a
    kick that follows the desired distance and does not aim can reach.  With
    ``max_turn_deg`` each kick may also be turned by up to that much towards each target, for
    free: what a kick with that much aim could reach.  A fall gets only its fall term."""
    th = np.radians(directions_deg)[:, None] * np.ones_like(desired)[None, :]
    d0 = np.ones_like(th) * desired[None, :]
    turn = th.ravel()[None, :] - np.radians(kicked_deg)[:, None]
    limit = np.radians(max_turn_deg)
    turn = turn - np.clip(turn, -limit, limit)
    d0 = d0.ravel()[None, :]
    x = np.clip(d0 * np.cos(turn), 0.0, distance[:, None])
    miss = np.sqrt(np.maximum(d0 ** 2 + x ** 2 - 2 * d0 * x * np.cos(turn), 0.0))
    return _mean_reward((d0 - miss) / d0, stable, fell)


def _mean_reward(accuracy: np.ndarray, stable: np.ndarray, fell: np.ndarray) -> float:
    """Mean multidir reward of per-kick (rows) x per-target accuracies; a fall earns only its
    fall term."""
    fall = np.array([fall_term(int(s)) for s in stable])[:, None]
    accuracy = np.where(fell[:, None], 0.0, accuracy)
    return float((MULTIDIR_WEIGHTS["accuracy"] * accuracy
                  + MULTIDIR_WEIGHTS["fall"] * fall).mean())


def needed_distance(target: float = TARGET) -> float:
    """The distance a kick must reach every time, aimed exactly, for mean reward ``target``."""
    lo, hi = DISTANCES
    desired = np.linspace(lo, hi, 7001)
    a, b = lo, hi
    for _ in range(60):
        mid = 0.5 * (a + b)
        mean = 100.0 * float(np.mean(np.minimum(mid, desired) / desired))
        a, b = (mid, b) if mean < target else (a, mid)
    return 0.5 * (a + b)


def main() -> None:
    """Print the oracle bound for the kick's distances."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("kick", nargs="?", default="ppo")
    ap.add_argument("--episodes", type=int, default=400)
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--first-seed", type=int, default=FIRST_SEED)
    args = ap.parse_args()
    seeds = list(range(args.first_seed, args.first_seed + args.episodes))
    robot, _ = kick_robot_task(args.kick)
    rows = kick_rows_parallel(args.kick, robot, "straight", seeds, args.processes)
    distance = np.array([r[0] for r in rows])
    stable = np.array([r[3] for r in rows])
    fell = np.array([r[2] for r in rows], dtype=bool)
    desired = np.linspace(*DISTANCES, 71)
    bound = oracle_reward(distance, stable, fell, desired)
    ends = np.array([[r[4], r[5]] for r in rows])
    grid = (np.linspace(*DIRECTIONS, 13), np.linspace(*DISTANCES, 15))
    as_kicked = as_kicked_reward(ends, stable, fell, *grid)
    kicked = np.array([r[6] for r in rows])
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
