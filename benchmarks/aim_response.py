"""How a trained kick's direction answers its actions: why PPO's noise teaches it no aim.

    python -m benchmarks.aim_response [KICK] [--episodes 60] [--std 0.02] [--offset 0.1]
        [--substeps 1 2 4] [--no-joints] [--windows 4-8 6-10] [--joints rle2 lle2]

Plays a multi-directional kick (default the bundled ``ppo-multidir``; a straight kick works
too) on held-out seeds of the straight scenario, the policy's mean action, and then the same
seeds again

1. with PPO's exploration: independent Gaussian noise of std ``--std`` on every action
   of every learning cycle;
2. with the same std as one constant offset per episode (noise correlated over the 18
   cycles, as gSDE would give);
3. with a constant offset of +-``--offset`` on one action entry at a time (each joint's
   target angle), to show which joints turn the kick and what that costs in distance; with
   ``--windows A-B ...`` again with the offset on learning cycles A..B only (the cycles
   around the foot's contact with the ball, whose cycle the noise-free line prints), for the
   ``--joints`` given (default all).

Rows 1 and 2 print the spread of the change in direction against the noise-free kick of the
same seed, so the start states' own spread (which no action causes) is taken out.  A
signal PPO can learn aim from is a change in direction that its exploration causes --
smoothly: rows 1 and 2 at several ``--substeps`` show how much of the change is the 20 ms
step resolving the foot-ball contact rather than the motion.
"""

from __future__ import annotations

import argparse

import numpy as np

from kicklab.env import make_env
from kicklab.kicks import Kick, load_kick
from kicklab.kicks.reach import split_entry
from kicklab.robot import get_robot
from kicklab.scenario import KICK_CYCLES
from kicklab.world import PhysicsSettings

FIRST_SEED = 910_000_000  #: held out: training seeds are far below, evaluation at 900,000,000


#: the ball counts as kicked once it moves faster than this (m/s)
CONTACT_SPEED = 0.3


def play(env, kick: Kick, seed: int, offset: np.ndarray, step_std: float,
         rng: np.random.Generator) -> tuple[float, float, bool, int]:
    """(direction deg, distance m, fell, contact cycle) of one episode: mean action + offset
    (one row, or one row per learning cycle) + step noise.  The contact cycle is the first
    learning cycle after which the ball moves (-1 if it never does)."""
    obs, _ = env.reset(seed=seed)
    kick.reset(env.actions)
    done, cycle, info, contact = False, 0, {}, -1
    rows = np.atleast_2d(offset)
    while not done:
        a = kick.act(obs, cycle) + rows[min(cycle, len(rows) - 1)]
        if step_std:
            a = a + rng.normal(0.0, step_std, a.shape)
        obs, _, done, _, info = env.step(np.clip(a, -1.0, 1.0))
        if contact < 0 and np.linalg.norm(env.unwrapped.world.ball_state()[1][:2]) > \
                CONTACT_SPEED:
            contact = cycle
        cycle += 1
    return float(info["direction_deg"]), float(info["distance"]), bool(info["fell"]), contact


def run(env, kick: Kick, seeds: range, offsets, step_std: float = 0.0,
        noise_seed: int = 0) -> np.ndarray:
    """Rows (direction, distance, fell, contact cycle) per seed; ``offsets`` is one array (a
    row, or a row per cycle) or one per seed."""
    rng = np.random.default_rng(noise_seed)
    per_seed = offsets if isinstance(offsets, list) else [offsets] * len(seeds)
    return np.array([play(env, kick, s, o, step_std, rng) for s, o in zip(seeds, per_seed)])


def paired_spread(base: np.ndarray, other: np.ndarray) -> tuple[float, float, int]:
    """(std of the direction change, mean distance change, falls) where neither run fell."""
    up = (base[:, 2] == 0) & (other[:, 2] == 0)
    d_dir = other[up, 0] - base[up, 0]
    return float(np.std(d_dir)), float(np.mean(other[up, 1] - base[up, 1])), int(other[:, 2].sum())


def main() -> None:
    """Print the three tables."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("kick", nargs="?", default="ppo-multidir")
    ap.add_argument("--episodes", type=int, default=60)
    ap.add_argument("--std", type=float, default=0.02, help="PPO's exploration std")
    ap.add_argument("--offset", type=float, default=0.1, help="one joint's constant offset")
    ap.add_argument("--substeps", type=int, nargs="+", default=[1])
    ap.add_argument("--no-joints", action="store_true", help="skip the per-joint table")
    ap.add_argument("--windows", nargs="+", default=[], metavar="A-B",
                    help="also offset each joint on learning cycles A..B only")
    ap.add_argument("--joints", nargs="+", default=None, help="joints of the window tables")
    args = ap.parse_args()
    if args.episodes < 2 or args.std <= 0 or args.offset <= 0 or min(args.substeps) < 1:
        ap.error("--episodes must be >= 2, --std and --offset > 0, --substeps >= 1")
    try:
        args.windows = [split_entry(f"x@{w}")[2] for w in args.windows]
    except ValueError as e:
        ap.error(f"--windows: {e}")
    kick = load_kick(args.kick)
    for n, substeps in enumerate(args.substeps):
        report(kick, args, substeps, joints=n == 0 and not args.no_joints)


def report(kick: Kick, args, substeps: int, joints: bool) -> None:
    """The noise rows (and with ``joints`` the per-joint table) at one substep count."""
    env = make_env(kick.robot, "multidir", directions=(0.0, 0.0), distances=(6.0, 6.0),
                   physics=PhysicsSettings(substeps=substeps))
    seeds = range(FIRST_SEED, FIRST_SEED + args.episodes)
    zero = np.zeros(env.action_space.shape)
    base = run(env, kick, seeds, zero)
    up = base[:, 2] == 0
    print(f"kick {args.kick}, substeps {substeps}, {args.episodes} held-out seeds, "
          "desired 0 deg / 6 m")
    print(f"  noise-free: direction {base[up, 0].mean():+.1f} +- {base[up, 0].std():.1f} deg "
          f"(the start states' spread), {base[up, 1].mean():.2f} m, falls {int(base[:, 2].sum())}")
    cycles, counts = np.unique(base[:, 3].astype(int), return_counts=True)
    print("  contact cycle (episodes): " + ", ".join(f"{c} ({n})" for c, n in zip(cycles, counts)))
    rng = np.random.default_rng(1)
    steps = run(env, kick, seeds, zero, step_std=args.std, noise_seed=2)
    held = [rng.normal(0.0, args.std, zero.shape) for _ in seeds]
    const = run(env, kick, seeds, held)
    print(f"  direction change against the same seed's noise-free kick, std {args.std}:")
    for label, rows in (("per-cycle noise (PPO)", steps), ("one offset per episode", const)):
        sd, dd, falls = paired_spread(base, rows)
        print(f"    {label:24s} direction change std {sd:5.2f} deg, distance {dd:+.2f} m, "
              f"falls {falls}")
    if joints:
        _joint_table(env, kick, seeds, base, up, zero, args.offset)
        for window in args.windows:
            _joint_table(env, kick, seeds, base, up, zero, args.offset, window, args.joints)
    env.close()


def _joint_table(env, kick: Kick, seeds: range, base: np.ndarray, up: np.ndarray,
                 zero: np.ndarray, offset: float, window: slice = slice(0, KICK_CYCLES),
                 only: list[str] | None = None) -> None:
    """Direction and distance change per joint target offset by +-``offset`` on the learning
    cycles of ``window``."""
    spec = get_robot(kick.robot)
    names = [spec.joints[i].effector for i in env.actions.index]
    print(f"  one target angle offset by +-{offset} (action units) on cycles "
          f"{window.start}..{window.stop - 1}:")
    print("    joint    direction (+ / -) deg   distance (+ / -) m   falls (+ / -)")
    for k, name in enumerate(names):
        if only and name not in only:
            continue
        cells = []
        for sign in (1.0, -1.0):
            off = np.zeros((KICK_CYCLES, *zero.shape))
            off[window, 2 * k] = sign * offset
            rows = run(env, kick, seeds, off)
            ok = (rows[:, 2] == 0) & up
            cells.append((float(np.mean(rows[ok, 0] - base[ok, 0])) if ok.any() else np.nan,
                          float(np.mean(rows[ok, 1] - base[ok, 1])) if ok.any() else np.nan,
                          int(rows[:, 2].sum())))
        print(f"    {name:6s} {cells[0][0]:+7.1f} / {cells[1][0]:+6.1f}      "
              f"{cells[0][1]:+6.2f} / {cells[1][1]:+5.2f}       "
              f"{cells[0][2]:3d} / {cells[1][2]:3d}")


if __name__ == "__main__":
    main()
