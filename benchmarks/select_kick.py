"""Pick a run's kick among its checkpoints, on monitoring seeds kept apart from the held-out ones.

    python -m benchmarks.select_kick RUN [--episodes 300] [--first-seed 800000000]
                                        [--last N] [--processes 2] [--max-falls F]

A PPO policy's mean action moves with every update, and so does the deterministic kick:
ten minutes of training can move its falls by several points.  ``kicklab train`` keeps each
checkpoint's kick in ``RUN/kicks/`` (the profile's ``keep_kicks``); this script plays each of
them (the last ``--last`` only, if given) on the same monitoring seeds, 800,000,000 upward by
default, far from the training seeds and disjoint from ``trained_kicks.py``'s held-out
900,000,000 upward, and prints one row per checkpoint.  The pick is the highest mean reward
among the kicks whose falls are within ``--max-falls`` percent (default: the issue's falls
target of the run's task, 7% straight, 10% multi-directional).  Measure the pick once on the
held-out seeds afterwards (``python benchmarks/trained_kicks.py KICK --episodes 1000``):
its monitoring figures owe part of their height to the pick.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from benchmarks.trained_kicks import kick_robot_task, kick_rows_parallel, summarise
from kicklab.kickfile import read_kick_file
from kicklab.runs import RunFolder

MONITOR_SEED = 800_000_000
FALLS_TARGET = {"straight": 7.0, "multidir": 10.0}  # percent of kicks, per task


def score(path: Path, seeds: list[int], processes: int) -> dict:
    """``trained_kicks.summarise`` of one kick on ``seeds``."""
    robot, task = kick_robot_task(str(path))
    return summarise(kick_rows_parallel(str(path), robot, task, seeds, processes))


def pick(scores: list[dict], max_falls: float) -> int | None:
    """Index of the highest mean reward among the scores with falls <= max_falls; None if none."""
    # falls are 100 * k / n: 21 of 300 is 7.000000000000001, which is 7%
    ok = [i for i, s in enumerate(scores) if s["falls"] <= max_falls + 1e-9]
    return max(ok, key=lambda i: scores[i]["reward"]) if ok else None


def main() -> None:
    """Print one row per kept checkpoint kick, and the pick."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run")
    ap.add_argument("--episodes", type=int, default=300)
    ap.add_argument("--first-seed", type=int, default=MONITOR_SEED)
    ap.add_argument("--last", type=int, default=0, help="only the last N kept kicks (0 = all)")
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--max-falls", type=float, default=None,
                    help="falls bound of the pick, %% (default: 7 straight, 10 multidir)")
    args = ap.parse_args()
    kicks = RunFolder(args.run).kept_kicks()[-args.last if args.last > 0 else 0:]
    if not kicks:
        sys.exit(f"error: {args.run} keeps no checkpoint kicks (no kicks/update-*.kick)")
    seeds = list(range(args.first_seed, args.first_seed + args.episodes))
    if args.max_falls is None:
        args.max_falls = FALLS_TARGET[kick_robot_task(str(kicks[-1]))[1]]
    print(f"{len(kicks)} kicks of {args.run}, seeds {seeds[0]}..{seeds[-1]}\n")
    print("| kick | update | hours | distance | median | p10 | falls | under 5 m | reward |")
    print("|---|---|---|---|---|---|---|---|---|")
    scores = []
    for path in kicks:
        m, s = read_kick_file(path)[1].get("metrics", {}), score(path, seeds, args.processes)
        scores.append(s)
        print(f"| {path.name} | {int(m.get('update', 0))} | {m.get('wall_s', 0) / 3600:.2f} "
              f"| {s['distance']:.2f} m | {s['median']:.2f} | {s['p10']:.2f} "
              f"| {s['falls']:.1f}% | {s['under5']:.1f}% | {s['reward']:.2f} |", flush=True)
    best = pick(scores, args.max_falls)
    if best is None:
        print(f"\nno kick within {args.max_falls:g}% falls")
    else:
        print(f"\npick: {kicks[best]} (highest mean reward with falls <= {args.max_falls:g}%)")


if __name__ == "__main__":
    main()
