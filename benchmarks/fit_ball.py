"""Fit the ball's two bounce parameters to recordings of the real server with CMA-ES.

    python benchmarks/fit_ball.py [--evals 40] [--seed 3] [--substeps 2]

Free parameters: ``BallSpec.restitution`` (ball on the ground) and
``BallSpec.robot_restitution`` (ball on the robot).  Fit set: the recorded drop M10a
(its first two apexes), the toe rebound M9c (rebound speed) and the slow kick M7a (ball
distance, top ball speed); check set, reported but never fitted: the drop from 1 m M10b,
the slower rebound M9b and the kick at another ball placement M7d.  The score is the
sum of squared relative errors.  Prints the best parameters and every figure of both
sets against the server's.  Needs ``shared/specs/simspark-replays/`` (``--replays``).
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import cma
import numpy as np

from kicklab.ball import BallSpec
from kicklab.replay import compare, replay_log
from kicklab.world import PhysicsSettings

DEFAULT_REPLAYS = Path(__file__).resolve().parents[2] / "shared" / "specs" / "simspark-replays"
FIT, CHECK = ("M10a", "M9c", "M7a"), ("M10b", "M9b", "M7d")


def figures(replays: Path, motion: str, physics: PhysicsSettings) -> list[tuple[float, float]]:
    """(kicklab, server) pairs: the first two bounce apexes of a drop, the rebound off a
    standing toe, or a kick's ball distance and top ball speed."""
    c = compare(*replay_log(replays / f"{motion}_commands.csv", replays / f"{motion}_run.csv",
                            physics=physics))
    if motion.startswith("M10"):
        ours, theirs = c.bounce_apexes
        return [(ours[i] if i < len(ours) else 0.0, theirs[i]) for i in range(2)]
    if motion.startswith("M9"):
        return [c.rebound_speed]
    return [c.ball_distance, c.top_ball_speed]


def physics_for(x, substeps: int) -> PhysicsSettings:
    """The world's physics with the two bounce parameters ``x``."""
    ground, robot = (float(v) for v in x)
    return replace(PhysicsSettings(), substeps=substeps,
                   ball=replace(BallSpec(), restitution=ground, robot_restitution=robot))


def score(x, replays: Path, substeps: int) -> float:
    """Sum of squared relative errors over the fit set."""
    physics = physics_for(x, substeps)
    pairs = [p for m in FIT for p in figures(replays, m, physics)]
    return float(sum(((a - b) / b) ** 2 for a, b in pairs))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replays", type=Path, default=DEFAULT_REPLAYS)
    ap.add_argument("--evals", type=int, default=40)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--substeps", type=int, default=PhysicsSettings().substeps)
    args = ap.parse_args()
    es = cma.CMAEvolutionStrategy([0.75, 0.75], 0.08,
                                  {"bounds": [[0.3, 0.3], [1.0, 1.0]], "seed": args.seed,
                                   "maxfevals": args.evals, "verbose": -9})
    while not es.stop():
        xs = es.ask()
        es.tell(xs, [score(x, args.replays, args.substeps) for x in xs])
    best = es.result.xbest
    print(f"best: restitution {best[0]:.3f}, robot_restitution {best[1]:.3f} "
          f"(score {es.result.fbest:.4f}, {es.result.evaluations} evaluations, "
          f"substeps {args.substeps})")
    physics = physics_for(best, args.substeps)
    for label, motions in (("fit", FIT), ("check", CHECK)):
        for m in motions:
            pairs = figures(args.replays, m, physics)
            text = ", ".join(f"{a:.3f} / {b:.3f} ({100 * (a - b) / b:+.0f}%)" for a, b in pairs)
            print(f"{label} {m}: {text}")


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
