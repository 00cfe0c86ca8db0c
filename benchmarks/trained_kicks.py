"""Quality of a trained kick on 1,000 kicks with seeds never used in training.

    python benchmarks/trained_kicks.py KICK [--episodes 1000] [--processes 2] [--noise 0.02]

Training seeds envs from ``seed * 1_000_003 + update`` upward; evaluation uses
seeds from 900,000,000 (``--first-seed``), far from any of them.  Straight
kicks: mean distance, share of kicks under 5 m, falls (targets: >= 8 m, <= 1%,
<= 7%).  Multi-directional kicks: mean reward over desired directions -30..30
deg and distances 3..10 m, falls (targets: >= 75, <= 10%).  The policy acts
deterministically (its mean action), or with ``--noise`` Gaussian noise of that std
added to every action, as during training.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp

import numpy as np

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.errors import KicklabError
from kicklab.kicks import NoisyKick, load_kick

FIRST_SEED = 900_000_000


def kick_rows(args: tuple[str, str, str, list[int], float]) -> list[tuple]:
    """(distance, reward, fell, stable cycles, ball end x, y in the kick frame, kicked
    direction deg, desired direction deg, desired distance) of the kick ``ref`` on each seed
    (one process)."""
    ref, robot, task, seeds, noise = args
    kwargs = {"directions": (-30.0, 30.0), "distances": (3.0, 10.0)} if task == "multidir" else {}
    env = make_env(robot, task, **kwargs)
    kick = load_kick(ref, robot)
    if noise > 0:
        kick = NoisyKick(kick, noise, seeds[0])
    out = []
    for s in seeds:
        r = run_episode(env, kick, s)
        out.append((r.distance, r.reward, r.fell, r.stable_cycles,
                    float(r.ball_end[0]), float(r.ball_end[1]), r.direction_deg,
                    r.desired_direction_deg, r.desired_distance, r.invalid is not None))
    env.close()
    return out


def kick_rows_parallel(ref: str, robot: str, task: str, seeds: list[int], processes: int = 2,
                       noise: float = 0.0) -> list[tuple]:
    """``kick_rows`` of every seed, the seeds dealt round-robin to ``processes`` processes."""
    jobs = [(ref, robot, task, seeds[i::processes], noise) for i in range(processes)]
    with mp.get_context("forkserver").Pool(processes) as pool:
        return [r for part in pool.map(kick_rows, jobs) for r in part]


def kick_robot_task(ref: str) -> tuple[str, str]:
    """(robot, task) of a bundled kick or kick file; keyframe kicks are straight kicks."""
    kick = load_kick(ref)
    meta = getattr(kick, "meta", {})
    return kick.robot, meta.get("task") or "straight"


def valid_rows(rows: list[tuple]) -> list[tuple]:
    """The ``kick_rows`` the physics guard accepted (kick statistics leave the others out)."""
    return [r for r in rows if not r[9]]


def summarise(rows: list[tuple]) -> dict[str, float]:
    """Mean, median, p10 and max distance, falls %, under-5-m %, mean reward of the valid
    ``kick_rows``, and the share of invalid ones (%)."""
    valid = valid_rows(rows) or rows
    d = np.array([r[0] for r in valid])
    return {"distance": float(d.mean()), "median": float(np.median(d)),
            "p10": float(np.percentile(d, 10)), "max": float(d.max()),
            "falls": 100 * float(np.mean([r[2] for r in valid])),
            "under5": 100 * float(np.mean(d < 5)),
            "reward": float(np.mean([r[1] for r in valid])),
            "invalid": 100 * float(np.mean([r[9] for r in rows]))}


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
        robot, task = kick_robot_task(args.kick)
    except KicklabError as e:  # a kick that does not load: its one-line reason
        ap.exit(2, f"trained_kicks.py: error: {e}\n")
    seeds = list(range(args.first_seed, args.first_seed + args.episodes))
    rows = kick_rows_parallel(args.kick, robot, task, seeds, args.processes, args.noise)
    d = np.array([r[0] for r in rows])
    fell = np.array([r[2] for r in rows])
    s = summarise(rows)
    print(f"kick {args.kick} ({robot}, {task}), {len(rows)} kicks, seeds {seeds[0]}..{seeds[-1]}, "
          f"action noise {args.noise:g}")
    print(f"  distance: mean {s['distance']:.2f} m, median {s['median']:.2f}, "
          f"p10 {s['p10']:.2f}, max {s['max']:.2f}")
    print(f"  kicks under 5 m: {s['under5']:.1f}%; falls: {s['falls']:.1f}%; invalid (physics "
          f"guard, left out of these figures): {s['invalid']:.1f}%")
    print(f"  mean reward: {s['reward']:.2f}")
    print(f"  without a fall: mean distance {d[~fell].mean() if (~fell).any() else 0:.2f} m")
    if task == "multidir":
        print_aim(np.array([r[6:9] for r in rows]), d, fell)


def aim_slope(desired: np.ndarray, kicked: np.ndarray) -> float:
    """Least-squares slope of the kicked over the desired value (1 = follows it exactly)."""
    x = desired - desired.mean()
    return float(np.dot(x, kicked - kicked.mean()) / np.dot(x, x))


def print_aim(aim: np.ndarray, distance: np.ndarray, fell: np.ndarray) -> None:
    """How well a multi-directional kick follows its desired direction and distance."""
    kicked_dir, want_dir, want_dist = aim[:, 0], aim[:, 1], aim[:, 2]
    up = ~fell
    print(f"  aim (kicks without a fall): direction slope "
          f"{aim_slope(want_dir[up], kicked_dir[up]):.3f}, distance slope "
          f"{aim_slope(want_dist[up], distance[up]):.3f} (1 = follows the input), "
          f"mean direction error {np.mean(np.abs(kicked_dir[up] - want_dir[up])):.1f} deg")


if __name__ == "__main__":
    main()
