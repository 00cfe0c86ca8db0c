"""Calibrate a multi-directional kick: fit the command it should be given, from sample kicks.

    python -m benchmarks.calibrate KICK --out FILE.kick [--seeds 300] [--first-seed 600000000]
        [--directions -30 -20 ... 30] [--distances 3 3.5 ... 10] [--check 600]
        [--save-samples S.npz | --samples S.npz]

Plays KICK on ``--seeds`` start states with every command (desired direction, distance) of
the grid, fits ``kicklab.kicks.calibrated.CommandModel`` (per command, the ball end from the
first observation) and writes FILE: KICK with the model, which then picks the command for
each kick.  ``--check N`` scores KICK and FILE side by side on N monitoring seeds
(800,000,000+, desired -30..30 deg, 3..10 m), as ``benchmarks/trained_kicks.py`` does.
``--save-samples`` keeps the sample kicks; ``--samples`` fits from such a file without playing
(the seed and grid options are then ignored: the file's samples decide).
Seeds 600,000,000+ are used for fitting only: training, monitoring (700M, 800M) and the
held-out evaluation (900M) use others.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import shlex
import sys
import time

import numpy as np

from benchmarks.trained_kicks import kick_rows_parallel, print_aim, summarise
from kicklab.env import make_env
from kicklab.errors import KicklabError
from kicklab.kicks import load_kick
from kicklab.kicks.calibrated import (
    FEATURES,
    RIDGE,
    CalibratedKick,
    CommandSamples,
    feature_columns,
    sample_commands,
    write_calibrated,
)
from kicklab.kicks.carried import unwrap

FIRST_SEED = 600_000_000
CHECK_SEED = 800_000_000
DIRECTIONS = [-30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0]
DISTANCES = [3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 7.0, 8.0, 9.0, 10.0]
BAND = {"directions": (-30.0, 30.0), "distances": (3.0, 10.0)}


def samples_job(args: tuple[str, list[int], list[tuple[float, float]], list[str]]
                ) -> CommandSamples:
    """The sample kicks of some seeds (one process)."""
    ref, seeds, commands, features = args
    kick = load_kick(ref)
    env = make_env(kick.robot, "multidir", **BAND)
    try:
        return sample_commands(env, kick, seeds, commands, features)
    finally:
        env.close()


def collect(ref: str, seeds: list[int], commands: list[tuple[float, float]],
            processes: int, features: list[str]) -> CommandSamples:
    """Sample kicks of every seed and command, the seeds dealt to ``processes`` processes."""
    jobs = [(ref, seeds[i::processes], commands, features) for i in range(processes)]
    with mp.get_context("forkserver").Pool(processes) as pool:
        return CommandSamples.concat(pool.map(samples_job, jobs))


def check(label: str, ref: str, robot: str, seeds: list[int], processes: int) -> None:
    """Print a kick's multidir statistics on ``seeds``."""
    rows = kick_rows_parallel(ref, robot, "multidir", seeds, processes)
    s = summarise(rows)
    print(f"{label}: mean reward {s['reward']:.2f}, falls {s['falls']:.1f}%, "
          f"distance {s['distance']:.2f} m")
    print_aim(np.array([r[6:9] for r in rows]), np.array([r[0] for r in rows]),
              np.array([r[2] for r in rows], dtype=bool))


def main() -> None:
    """Collect, fit, write, and optionally check."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("kick")
    ap.add_argument("--out", required=True)
    ap.add_argument("--seeds", type=int, default=300)
    ap.add_argument("--first-seed", type=int, default=FIRST_SEED)
    ap.add_argument("--directions", type=float, nargs="+", default=DIRECTIONS)
    ap.add_argument("--distances", type=float, nargs="+", default=DISTANCES)
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--features", nargs="+", default=list(FEATURES),
                    help="observation fields the model reads (kicklab.layout)")
    ap.add_argument("--ridge", type=float, default=RIDGE, help="ridge penalty of the fit")
    ap.add_argument("--check", type=int, default=0, help="monitoring seeds to score on (0: none)")
    ap.add_argument("--save-samples", metavar="NPZ", help="also write the sample kicks here")
    ap.add_argument("--samples", metavar="NPZ", help="fit from these samples instead of playing")
    args = ap.parse_args()
    try:
        kick = load_kick(args.kick)
        if getattr(kick, "meta", {}).get("task") != "multidir":
            raise KicklabError(f"{args.kick} is not a multi-directional kick")
        if isinstance(unwrap(kick), CalibratedKick):
            raise KicklabError(f"{args.kick} is calibrated already; calibrate the kick it "
                               f"calibrates ({kick.meta['calibration'].get('from')})")
        seeds = list(range(args.first_seed, args.first_seed + args.seeds))
        commands = [(a, d) for a in args.directions for d in args.distances]
        t0 = time.time()
        if args.samples:
            samples = CommandSamples.load(args.samples)
            width = len(feature_columns(kick.robot, args.features))
            if samples.features.shape[1] != width:
                raise KicklabError(f"the samples hold {samples.features.shape[1]} features, "
                                   f"--features {' '.join(args.features)} are {width}")
        else:
            samples = collect(args.kick, seeds, commands, args.processes, args.features)
        if args.save_samples:
            samples.save(args.save_samples)
        model = samples.fit(args.ridge)
        grid = len(model.commands)
        info = {"from": args.kick, "seeds": len(samples.fell) // grid,
                "first_seed": None if args.samples else args.first_seed,
                "samples_file": args.samples, "samples": len(samples.fell),
                "ridge": args.ridge,
                "made_by": "python -m benchmarks.calibrate " + shlex.join(sys.argv[1:])}
        write_calibrated(args.kick, args.out, model, info, args.features)
    except KicklabError as e:
        ap.exit(2, f"calibrate: error: {e}\n")
    print(f"{len(samples.fell)} sample kicks ({len(samples.fell) // grid} seeds x {grid} commands) "
          f"in {time.time() - t0:.0f} s; {100 * samples.fell.mean():.1f}% fell; wrote {args.out}")
    if args.check:
        seeds = list(range(CHECK_SEED, CHECK_SEED + args.check))
        check(f"{args.kick} as it is", args.kick, kick.robot, seeds, args.processes)
        check(f"{args.out} (calibrated)", args.out, kick.robot, seeds, args.processes)


if __name__ == "__main__":
    main()
