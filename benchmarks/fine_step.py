"""Does a kick's distance survive a finer physics step?

    python benchmarks/fine_step.py [--kicks genetic ppo keyframe] [--episodes 100]
                                   [--substeps 2 8]

Plays each kick on the same held-out seeds at each physics substep count (the world's
default is 2 per 20 ms cycle) and prints mean distance, falls and invalid episodes: a kick
that lives on the step's contact glitches (a foot deep in the ball, pushed out) loses its
distance when the step is finer.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from kicklab.evaluation import EngineSettings, evaluate, held_out, kick_info
from kicklab.world import PhysicsSettings


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kicks", nargs="+", default=["genetic", "ppo", "keyframe"])
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--substeps", type=int, nargs="+", default=[2, 8])
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    print("| kick | substeps | mean distance (m) | median | falls | invalid |")
    print("|---|---|---|---|---|---|")
    for ref in args.kicks:
        info = kick_info(ref, "naotoe")
        for n in args.substeps:
            env = {"physics": replace(PhysicsSettings(), substeps=n)}
            ev = evaluate(info, held_out(args.episodes), EngineSettings(args.workers, 0.0, env))
            valid = ev.valid()
            d = [r.distance for r in valid]
            print(f"| {ref} | {n} | {np.mean(d):.2f} | {np.median(d):.2f} | "
                  f"{100 * np.mean([r.fell for r in valid]):.0f}% | "
                  f"{len(ev.played()) - len(valid)} |")


if __name__ == "__main__":
    main()
