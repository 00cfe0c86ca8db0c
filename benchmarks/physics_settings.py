"""Choose the solver and substeps by measurement.

    python benchmarks/physics_settings.py [--kick keyframe] [--episodes 10]

For each candidate (constraint solver, substeps per 20 ms cycle, iterations):
NAOToe standing 10 s in the zero pose after a beam (torso tilt, feet slide,
foot-force steadiness as std/mean of the summed vertical force), cycles/s of
that standing run, and the mean ball distance of a fixed scripted kick (the
bundled keyframe kick, seeds 0..N-1) -- which must change < 10% when the step
is refined further.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
import pybullet

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.kicks import load_kick
from kicklab.robot import NAOTOE
from kicklab.world import PhysicsSettings, World

CANDIDATES = [  # (label, solver, substeps, iterations)
    ("SI (Bullet default)", pybullet.CONSTRAINT_SOLVER_LCP_SI, 1, 50),
    ("SI (Bullet default)", pybullet.CONSTRAINT_SOLVER_LCP_SI, 4, 50),
    ("Dantzig", pybullet.CONSTRAINT_SOLVER_LCP_DANTZIG, 1, 50),
    ("Dantzig", pybullet.CONSTRAINT_SOLVER_LCP_DANTZIG, 2, 50),
    ("Dantzig", pybullet.CONSTRAINT_SOLVER_LCP_DANTZIG, 4, 50),
]


def _use_solver(world: World, solver: int) -> None:
    world.client.setPhysicsEngineParameter(constraintSolverType=solver)


def standing(solver: int, physics: PhysicsSettings) -> tuple[float, float, float, float]:
    """(tilt deg, max foot slide mm, force std/mean %, cycles/s) of 10 s standing."""
    w = World(NAOTOE, physics)
    _use_solver(w, solver)
    w.place_ball(8.0, 8.0)
    w.beam(0.0, 0.0, 0.0)
    for _ in range(100):
        w.cycle()
    feet = ["lfoot", "rfoot"]
    start = [np.array(w.client.getLinkState(w.robot, w.link_index[f])[0]) for f in feet]
    forces, t0 = [], time.perf_counter()
    for _ in range(500):
        p = w.cycle()
        forces.append(sum(p.force(s.name) for s in NAOTOE.force_sensors))
    rate = 500 / (time.perf_counter() - t0)
    end = [np.array(w.client.getLinkState(w.robot, w.link_index[f])[0]) for f in feet]
    slide = max(float(np.linalg.norm(a - b)) for a, b in zip(start, end)) * 1000
    tilt = float(np.degrees(np.arccos(min(1.0, w.torso_pose()[1][2, 2]))))
    w.close()
    return tilt, slide, 100 * float(np.std(forces) / max(np.mean(forces), 1e-9)), rate


def kick_distance(solver: int, physics: PhysicsSettings, kick_ref: str,
                  episodes: int) -> tuple[float, int]:
    """(mean distance m, falls) of the scripted kick on seeds 0..episodes-1."""
    env = make_env("naotoe", "straight", physics=physics)
    _use_solver(env.world, solver)
    kick = load_kick(kick_ref, "naotoe")
    rows = [run_episode(env, kick, s) for s in range(episodes)]
    env.close()
    return float(np.mean([r.distance for r in rows])), sum(r.fell for r in rows)


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kick", default="keyframe")
    ap.add_argument("--episodes", type=int, default=10)
    args = ap.parse_args()
    print("| solver | substeps | iterations | tilt after 10 s (deg) | feet slide (mm) | "
          "force std/mean | standing cycles/s | kick mean distance (m) | kick falls |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, solver, substeps, iters in CANDIDATES:
        physics = replace(PhysicsSettings(), substeps=substeps, solver_iterations=iters)
        tilt, slide, steady, rate = standing(solver, physics)
        dist, falls = kick_distance(solver, physics, args.kick, args.episodes)
        print(f"| {label} | {substeps} | {iters} | {tilt:.2f} | {slide:.1f} | {steady:.1f}% | "
              f"{rate:,.0f} | {dist:.2f} | {falls}/{args.episodes} |", flush=True)


if __name__ == "__main__":
    main()
