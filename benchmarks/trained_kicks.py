"""Quality of a trained kick on 1,000 kicks with seeds never used in training.

    python benchmarks/trained_kicks.py KICK [--episodes 1000] [--processes 2] [--noise 0.02]

Training seeds envs from ``seed * 1_000_003 + update`` upward; evaluation uses the held-out
band, seeds from 900,000,000 (``--first-seed``), far from any of them.  Straight kicks: mean
distance, share of kicks under 5 m, falls (targets: >= 8 m, <= 1%, <= 7%).
Multi-directional kicks: mean reward over desired directions -30..30 deg and distances
3..10 m, falls (targets: >= 75, <= 10%).  The policy acts deterministically (its mean
action), or with ``--noise`` Gaussian noise of that std added to every action, as during
training.  Every episode is the evaluation engine's (``kicklab.evaluation``).
"""

from __future__ import annotations

import argparse

import numpy as np

from kicklab.aiming import aim_fit
from kicklab.episodes import EpisodeResult
from kicklab.errors import KicklabError
from kicklab.evaluation import HELD_OUT_SEED, EngineSettings, evaluate, held_out, kick_info
from kicklab.kickstats import summarise

FIRST_SEED = HELD_OUT_SEED


def kick_results(ref: str, seeds: int, first_seed: int = FIRST_SEED, processes: int = 2,
                 noise: float = 0.0) -> list[EpisodeResult]:
    """The kick's episodes on ``seeds`` consecutive seeds (the engine's, on its own robot and
    task)."""
    ev = evaluate(kick_info(ref), held_out(seeds, first_seed),
                  EngineSettings(workers=processes, noise=noise))
    return ev.played()


def print_aim(results: list[EpisodeResult]) -> None:
    """How well a multi-directional kick follows its desired direction and distance."""
    fit = aim_fit(results)
    print(f"  aim (kicks without a fall): direction slope {fit.direction_slope:.3f}, distance "
          f"slope {fit.distance_slope:.3f} (1 = follows the input), mean direction error "
          f"{fit.direction_error_deg:.1f} deg")


def main() -> None:
    """Print the kick's statistics."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("kick")
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--first-seed", type=int, default=FIRST_SEED)
    ap.add_argument("--noise", type=float, default=0.0, help="action noise std (0 = mean)")
    args = ap.parse_args()
    try:
        info = kick_info(args.kick)
    except KicklabError as e:  # a kick that does not load: its one-line reason
        ap.exit(2, f"trained_kicks.py: error: {e}\n")
    rows = kick_results(args.kick, args.episodes, args.first_seed, args.processes, args.noise)
    s = summarise(rows, info.task == "multidir")
    up = [r.distance for r in rows if not r.fell]
    print(f"kick {args.kick} ({info.robot}, {info.task}), {len(rows)} kicks, seeds "
          f"{args.first_seed}..{args.first_seed + len(rows) - 1}, action noise {args.noise:g}")
    print(f"  distance: mean {s.distance_mean:.2f} m, median {s.distance_median:.2f}, "
          f"p10 {s.distance_p10:.2f}, max {s.distance_max:.2f}")
    print(f"  kicks under 5 m: {s.under5_per_100:.1f}%; falls: {s.falls_per_100:.1f}%; invalid "
          f"(physics guard, left out of these figures): {s.invalid_per_100:.1f}%")
    print(f"  mean reward: {s.reward_mean:.2f}")
    print(f"  without a fall: mean distance {np.mean(up) if up else 0:.2f} m")
    if info.task == "multidir":
        print_aim(rows)


if __name__ == "__main__":
    main()
