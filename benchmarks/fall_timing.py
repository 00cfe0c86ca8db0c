"""When kicks fall: during the 18 kick cycles or in the recovery after them.

    python benchmarks/fall_timing.py [--kick keyframe] [--noise 0 0.01 0.02] \\
        [--recovery step stand] [--episodes 100] [--processes 2]

Plays a kick on seeded episodes (seeds from ``--first-seed``), with Gaussian
noise of each listed std added to every action (as PPO explores; ``--noise-on
angles speeds`` adds it to the target angles or the max speeds only), and after
the kick either steps in place (the paper's stability check) or stands still.
Prints, per row, the fall rate, how many falls happen in the kick cycles and
how many in the recovery, the stable cycles of the falls in bins, and the mean
distance.  If standing still falls as often as stepping, the falls come from
the state the kick ends in, not from the recovery motion.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp

import numpy as np

from kicklab.env import make_env, with_scenario
from kicklab.episodes import run_episode
from kicklab.kicks import NOISE_ON, NoisyKick, load_kick
from kicklab.scenario import KICK_CYCLES

BINS = (0, 18, 30, 45, 60, 75, 88)


def _rows(args: tuple[str, str, float, str, str, list[int]]) -> list[tuple[int, float]]:
    ref, robot, noise, on, recovery, seeds = args
    env = make_env(robot, "straight", scenario=with_scenario(recovery=recovery))
    kick = load_kick(ref, robot)
    if noise > 0:
        kick = NoisyKick(kick, noise, seeds[0], on)
    out = [(r.stable_cycles, r.distance) for r in (run_episode(env, kick, s) for s in seeds)]
    env.close()
    return out


def measure(ref: str, robot: str, noise: float, on: str, recovery: str, seeds: list[int],
            processes: int) -> dict[str, object]:
    """Fall statistics of one (noise, noise on, recovery) row."""
    chunks = [seeds[i::processes] for i in range(processes)]
    jobs = [(ref, robot, noise, on, recovery, c) for c in chunks if c]
    with mp.get_context("forkserver").Pool(len(jobs)) as pool:
        rows = [r for part in pool.map(_rows, jobs) for r in part]
    stable = np.array([s for s, _ in rows])
    fell = stable < 88
    hist = np.histogram(stable[fell], bins=BINS)[0] if fell.any() else np.zeros(len(BINS) - 1)
    return {"falls": float(fell.mean()), "in_kick": int((stable[fell] <= KICK_CYCLES).sum()),
            "in_recovery": int((stable[fell] > KICK_CYCLES).sum()), "hist": hist.astype(int),
            "distance": float(np.mean([d for _, d in rows]))}


def main() -> None:
    """Print one row per noise level and recovery."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kick", default="keyframe")
    ap.add_argument("--robot", default="naotoe")
    ap.add_argument("--noise", type=float, nargs="+", default=[0.0, 0.01, 0.02])
    ap.add_argument("--noise-on", nargs="+", choices=NOISE_ON, default=["all"],
                    help="which action entries get the noise")
    ap.add_argument("--recovery", nargs="+", default=["step", "stand"])
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--first-seed", type=int, default=5000)
    ap.add_argument("--processes", type=int, default=2)
    args = ap.parse_args()
    seeds = list(range(args.first_seed, args.first_seed + args.episodes))
    bins = " ".join(f"{a + 1}-{b}" for a, b in zip(BINS[:-1], BINS[1:]))
    print(f"kick {args.kick}, {args.episodes} episodes from seed {args.first_seed}")
    print(f"| noise | on | recovery | falls | in kick | in recovery | falls by stable cycles "
          f"({bins}) | mean distance, m |")
    print("|---|---|---|---|---|---|---|---|")
    rows = [(n, on, rec) for n in args.noise for on in (args.noise_on if n > 0 else ["all"])
            for rec in args.recovery]
    for noise, on, recovery in rows:
        m = measure(args.kick, args.robot, noise, on, recovery, seeds, args.processes)
        print(f"| {noise:g} | {on} | {recovery} | {100 * m['falls']:.0f}% | {m['in_kick']} | "
              f"{m['in_recovery']} | {' '.join(str(h) for h in m['hist'])} | "
              f"{m['distance']:.2f} |", flush=True)


if __name__ == "__main__":
    main()
