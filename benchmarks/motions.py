"""Scripted motions: falls while standing 60 s and stepping in place 30 s.

    python benchmarks/motions.py [--runs 100] [--processes 2] [--robots naotoe nao]

Each run beams the robot (stand pose) to the field centre with SimSpark's beam
noise (+-5 cm, +-10 deg, seeded by the run index), lets it settle, then stands
still for 60 s or steps in place for 30 s.  Targets: standing 100 of 100
without a fall, stepping >= 99 of 100, for NAO and NAOToe.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp

import numpy as np

from kicklab.motions import run_motion


def _job(args):
    return run_motion(*args)


def main() -> None:
    """Print falls per robot and motion."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--robots", nargs="+", default=["naotoe", "nao"], choices=["naotoe", "nao"])
    args = ap.parse_args()
    print("| robot | motion | runs | falls | mean drift (m) |\n|---|---|---|---|---|")
    with mp.get_context("spawn").Pool(args.processes) as pool:
        for robot in args.robots:
            for motion, seconds in (("stand", 60.0), ("step", 30.0)):
                out = pool.map(_job, [(robot, motion, s, seconds) for s in range(args.runs)])
                falls = sum(f for f, _ in out)
                drift = np.mean([d for _, d in out])
                print(f"| {robot} | {motion} {seconds:.0f} s | {args.runs} | {falls} | "
                      f"{drift:.3f} |", flush=True)


if __name__ == "__main__":
    main()
