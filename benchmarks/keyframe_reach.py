"""Which starts an open-loop keyframe kick reaches, and what picking a kick by start gains.

    python -m benchmarks.keyframe_reach [KICK ...] [--episodes 200] [--substeps 1 2]
        [--first-seed 1000] [--good 2.0]

Plays each kick (default: the bundled ``keyframe`` and the two longer-reach variants
in ``benchmarks/data/``) on the same held-out seeds of the straight task at each
substep count, and prints, per bin of the torso's start offset x behind the ball,
how many episodes sent the ball >= 2 m without a fall (the keyframe target counts
these; ``--good 5`` counts the straight target's 5 m instead) and the mean distance.
Then the best a two-kick selector could do: the first kick from starts
nearer than a threshold, the other from farther ones -- an upper bound for a
keyframe that chooses its variant from where the ball is.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.kicks import load_kick
from kicklab.world import PhysicsSettings

DEFAULT_KICKS = ("keyframe", "benchmarks/data/keyframe_reach_start.toml",
                 "benchmarks/data/keyframe_ss1_only.toml")
GOOD_DISTANCE = 2.0


def good_by_start(ref: str, seeds: range, substeps: int, good_m: float = GOOD_DISTANCE
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(start x, True where the ball went >= ``good_m`` and the robot stayed up, distance)
    per episode."""
    env = make_env("naotoe", "straight", physics=replace(PhysicsSettings(), substeps=substeps))
    kick = load_kick(ref, "naotoe")
    rows = [run_episode(env, kick, s) for s in seeds]
    env.close()
    start_x = np.array([r.start_offset[0] for r in rows])
    good = np.array([r.distance >= good_m and not r.fell for r in rows])
    return start_x, good, np.array([r.distance for r in rows])


def best_split(start_x: np.ndarray, near: np.ndarray, far: np.ndarray) -> tuple[float, int]:
    """(threshold, good episodes) of the best 'near kick above it, far kick below it' choice."""
    options = [(t, int(np.where(start_x < t, far, near).sum()))
               for t in np.unique(np.concatenate([start_x, [np.inf]]))]
    return max(options, key=lambda o: o[1])


def _cell(result: tuple[np.ndarray, np.ndarray, np.ndarray], m: np.ndarray) -> str:
    """'good / mean distance' of one kick over the episodes selected by ``m``."""
    _, good, dist = result
    text = f"{int(good[m].sum())} / {dist[m].mean():.2f}" if m.any() else "-"
    return f"{text:>26}"


def main() -> None:
    """Print the per-bin table and the best two-kick split per substep count."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("kicks", nargs="*", default=list(DEFAULT_KICKS))
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--substeps", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--good", type=float, default=GOOD_DISTANCE,
                    help="distance (m) an episode must reach without a fall to count")
    args = ap.parse_args()
    if args.episodes < 2 or min(args.substeps) < 1 or args.good < 0:
        ap.error("--episodes must be >= 2, --substeps >= 1 and --good >= 0")
    seeds = range(args.first_seed, args.first_seed + args.episodes)
    for ss in args.substeps:
        results = {ref: good_by_start(ref, seeds, ss, args.good) for ref in args.kicks}
        start_x = results[args.kicks[0]][0]
        edges = np.linspace(start_x.min(), start_x.max() + 1e-9, 7)
        print(f"substeps {ss}, seeds {seeds.start}..{seeds.stop - 1}: "
              f">= {args.good:g} m without a fall / mean distance (m)")
        names = "  ".join(f"{ref.split('/')[-1]:>26}" for ref in args.kicks)
        print(f"  start x (m)        n  {names}")
        for lo, hi in zip(edges[:-1], edges[1:]):
            m = (start_x >= lo) & (start_x < hi)
            cells = "  ".join(_cell(results[ref], m) for ref in args.kicks)
            print(f"  {lo:+.3f}..{hi:+.3f}  {int(m.sum()):>4}  {cells}")
        every = np.ones(len(start_x), dtype=bool)
        totals = "  ".join(_cell(results[ref], every) for ref in args.kicks)
        print(f"  all              {len(start_x):>4}  {totals}")
        base = results[args.kicks[0]][1]
        for ref in args.kicks[1:]:
            t, n = best_split(start_x, base, results[ref][1])
            print(f"  best split, {args.kicks[0]} nearer than x = {t:+.3f}, "
                  f"{ref.split('/')[-1]} farther: {n} of {len(start_x)}")


if __name__ == "__main__":
    main()
