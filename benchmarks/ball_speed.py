"""How fast kicks send the ball: peak ball speed and height after the trigger.

    python benchmarks/ball_speed.py KICK [KICK ...] [--robot naotoe] [--episodes 50]

For each kick (a bundled name, a keyframe ``.toml`` or a ``.kick`` file) plays
seeded episodes of the straight task (seeds from ``--first-seed``) and records,
from the trigger on, the ball's peak speed and peak centre height.  Prints the
mean and the best of the peak speeds, the mean distance and the falls.  The
ball's roll-out is linear in its speed (final distance = 0.677 v0 in SimSpark
and in kicklab, BENCHMARKS.md), so a ball rolling from the foot needs ~12 m/s
to end 8 m away; this says how far the kicks are from that.
"""

from __future__ import annotations

import argparse

import numpy as np

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.kicks import load_kick

ROLL_OUT = 0.677  #: final distance per m/s of a ball rolling from rest on the ground


def peaks(ref: str, robot: str, seeds: list[int]) -> list[tuple[float, float, float, bool]]:
    """(peak ball speed m/s, peak height m, distance m, fell) per seeded episode."""
    env = make_env(robot, "straight")
    kick = load_kick(ref, robot)
    out = []
    for s in seeds:
        track = {"v": 0.0, "z": 0.0}

        def hook(info, track=track):
            if info.trigger_cycle is None:
                return
            _, v, _ = info.world.ball_state()
            track["v"] = max(track["v"], float(np.linalg.norm(v)))
            track["z"] = max(track["z"], float(info.ball_pos[2]))

        r = run_episode(env, kick, s, on_cycle=hook)
        out.append((track["v"], track["z"], r.distance, r.fell))
    env.close()
    return out


def main() -> None:
    """Print one row per kick."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("kicks", nargs="+")
    ap.add_argument("--robot", default="naotoe")
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--first-seed", type=int, default=2000)
    args = ap.parse_args()
    seeds = list(range(args.first_seed, args.first_seed + args.episodes))
    print(f"{args.episodes} episodes from seed {args.first_seed}, robot {args.robot}")
    print("| kick | peak ball speed, mean (m/s) | best (m/s) | peak height, mean (m) | "
          "mean distance (m) | falls | roll-out of the best speed (m) |")
    print("|---|---|---|---|---|---|---|")
    for ref in args.kicks:
        rows = np.array(peaks(ref, args.robot, seeds), dtype=float)
        v, z, d, fell = rows.T
        print(f"| {ref} | {v.mean():.2f} | {v.max():.2f} | {z.mean():.3f} | {d.mean():.2f} | "
              f"{100 * fell.mean():.0f}% | {ROLL_OUT * v.max():.1f} |", flush=True)


if __name__ == "__main__":
    main()
