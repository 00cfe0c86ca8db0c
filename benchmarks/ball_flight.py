"""How much the 20 ms physics step changes a kicked ball's distance.

    python -m benchmarks.ball_flight [KICK ...] [--episodes 100] [--first-seed 900000000]

kicklab steps physics once per 20 ms cycle (chosen for the robot).  Before the
ball-landing fix Bullet's own bounce at that step came back too high (restitution ~0.9) and chipped
kicks went up to 10 % too far; ``kicklab.ball.BallStep`` now solves landings in
closed form.  This script checks what is left of the step dependence.  For each
kick it plays seeded straight episodes, takes the ball's state (position, velocity,
spin) the cycle its speed peaks after the trigger, and flies that ball alone (robot
beamed away) for the rest of the 8 s at 1 and at 8 substeps: the 8-substep flight
is the closer to converged, and the ratio says how much the step size changes the
kick's distance.  Also prints the drop test: a ball released 0.15 m up, its first
bounce apexes and when it settles.
"""

from __future__ import annotations

import argparse

import numpy as np

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.fidelity import FLIGHT_SECONDS as SECONDS
from kicklab.fidelity import ball_world, drop_test, fly
from kicklab.kicks import load_kick
from kicklab.world import CYCLE

FIRST_SEED = 900_000_000
SUBSTEPS = (1, 8)


def kicked_balls(ref: str, seeds: list[int]) -> list[tuple[np.ndarray, np.ndarray, np.ndarray,
                                                            int, float]]:
    """(ball position relative to its start, velocity, spin at its peak speed, cycles since
    the trigger, episode distance) per seeded episode of the kick ``ref``."""
    kick = load_kick(ref)
    env = make_env(kick.robot, "straight")
    out = []
    for seed in seeds:
        best = {"speed": -1.0}

        def hook(info, best=best) -> None:
            pos, vel, spin = info.world.ball_state()
            best.setdefault("origin", np.array([pos[0], pos[1], 0.0]))
            if info.trigger_cycle is None:
                return
            if np.linalg.norm(vel) > best["speed"]:
                best.update(speed=float(np.linalg.norm(vel)), state=(pos, vel, spin),
                            after=info.cycle - info.trigger_cycle)

        result = run_episode(env, kick, seed, on_cycle=hook)
        pos, vel, spin = best["state"]
        out.append((pos - best["origin"], vel, spin, best["after"], result.distance))
    env.close()
    return out


def main() -> None:
    """Print the drop test and, per kick, the distance at 1 and 8 substeps of ball flight."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("kicks", nargs="*", default=["ppo", "keyframe"])
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--first-seed", type=int, default=FIRST_SEED)
    args = ap.parse_args()
    for ss in SUBSTEPS:
        apexes, settled = drop_test(ss)
        shown = ", ".join(f"{a:.3f}" for a in apexes)
        print(f"drop from 0.15 m, {ss} substep(s): apexes {shown} m, rests after {settled:.2f} s")
    worlds = {ss: ball_world(ss) for ss in SUBSTEPS}
    seeds = list(range(args.first_seed, args.first_seed + args.episodes))
    for ref in args.kicks:
        rows = kicked_balls(ref, seeds)
        dist = {ss: np.array([fly(worlds[ss], p, v, w, int(SECONDS / CYCLE) - after)
                              for p, v, w, after, _ in rows]) for ss in SUBSTEPS}
        episode = np.array([r[4] for r in rows])
        ratio = dist[1].mean() / dist[8].mean()
        moved = dist[8] > 0.1  # per-kick ratios of kicks that moved the ball
        print(f"{ref}: {len(rows)} kicks; episode distance {episode.mean():.2f} m; ball flown "
              f"alone from its peak speed: {dist[1].mean():.2f} m at 1 substep, "
              f"{dist[8].mean():.2f} m at 8; 1-substep inflation {100 * (ratio - 1):+.1f}% "
              f"(per kick: median {100 * np.median(dist[1][moved] / dist[8][moved] - 1):+.1f}%, "
              f"max {100 * np.max(dist[1][moved] / dist[8][moved] - 1):+.1f}%)")
    for world in worlds.values():
        world.close()


if __name__ == "__main__":
    main()
