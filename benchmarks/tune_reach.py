"""Find a reach correction for a straight kick by CMA-ES on the starts it misses.

    python -m benchmarks.tune_reach [--kick FILE] [--ref 0.225] [--span 0.05] [--evals 150]
        [--episodes 40] [--test-episodes 60] [--sigma 0.08] [--seed 3] [--out FILE]

Plays the kick (default the bundled ``ppo``'s own file, ``trained/ppo-straight-1/kicks/
update-01565.kick``) as a ``kicklab.kicks.reach.ReachKick``: for a ball more than ``--ref``
m ahead of the torso, every leg joint's angle action moves by gain * ramp on all 18 cycles.
CMA-ES searches the 14 gains for the mean distance (0 for a kick that falls) on
``--episodes`` far starts (ramp >= 0.3, seeds from 930,000,000); the best candidate is then
measured on ``--test-episodes`` other far starts (seeds from 940,000,000), never tuned on.
Both figures are printed, before and after, and the gains are written as a reach kick file
(``--out``) that ``load_kick`` and ``kicklab train --init`` read.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from benchmarks.search import (
    add_search_options,
    cma_search,
    search_options_ok,
    write_kick_file,
)
from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.kicks import load_kick
from kicklab.kicks.reach import ReachKick
from kicklab.robot import get_robot

TUNE_FIRST, TEST_FIRST = 930_000_000, 940_000_000
MIN_RAMP = 0.3  #: a far start: the correction is at least this share of its gain
DEFAULT_KICK = "trained/ppo-straight-1/kicks/update-01565.kick"


def far_seeds(env, probe: ReachKick, first: int, n: int) -> list[int]:
    """The first ``n`` seeds from ``first`` whose start puts the ball far ahead."""
    out, seed = [], first
    while len(out) < n:
        obs, _ = env.reset(seed=seed)
        if probe.ramp(obs) >= MIN_RAMP:
            out.append(seed)
        seed += 1
    return out


def score(env, kick, seeds: list[int]) -> tuple[float, float, int]:
    """(mean distance with falls as 0, mean distance, falls) over ``seeds``."""
    rows = [run_episode(env, kick, s) for s in seeds]
    return (float(np.mean([0.0 if r.fell else r.distance for r in rows])),
            float(np.mean([r.distance for r in rows])), sum(r.fell for r in rows))


def reach_toml(name: str, base: str, ref: float, span: float, gains: dict[str, float],
               made_by: str) -> str:
    """The reach kick file for these gains."""
    lines = [f"# A reach correction for {base}, found by benchmarks/tune_reach.py.",
             f"name = {json.dumps(name)}", f"base = {json.dumps(base)}", f"reach_ref = {ref!r}",
             f"reach_span = {span!r}", f"made_by = {json.dumps(made_by)}", "[gain]"]
    lines += [f"{eff} = {round(g, 4)!r}" for eff, g in gains.items()]
    return "\n".join(lines) + "\n"


def main() -> None:
    """Tune, print before/after on tuning and test starts, write the file."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kick", default=DEFAULT_KICK)
    ap.add_argument("--ref", type=float, default=0.225, help="m ahead where the ramp starts")
    ap.add_argument("--span", type=float, default=0.05, help="m over which it reaches 1")
    add_search_options(ap, evals=150, episodes=40, test_episodes=60, sigma=0.08, seed=3,
                       name="ppo-reach")
    args = ap.parse_args()
    if not search_options_ok(args) or not (0 < args.ref < 1 and 0 < args.span < 1):
        ap.error("--evals/--episodes/--test-episodes must be >= 1, --sigma > 0, "
                 "--ref and --span in 0..1 m")
    base = load_kick(args.kick)
    leg = [j.effector for j in get_robot(base.robot).joints if j.group == "leg"]
    env = make_env(base.robot, "straight")

    def kick_of(x) -> ReachKick:
        return ReachKick(args.name, base, dict(zip(leg, map(float, x))), args.ref, args.span)

    zero = kick_of(np.zeros(len(leg)))
    tune = far_seeds(env, zero, TUNE_FIRST, args.episodes)
    test = far_seeds(env, zero, TEST_FIRST, args.test_episodes)
    print(f"base kick {args.kick}: tuning starts {_fmt(score(env, base, tune))}, "
          f"test starts {_fmt(score(env, base, test))}", flush=True)
    best, _, _ = cma_search(np.zeros(len(leg)), args.sigma, args.seed, args.evals,
                            lambda xs: [score(env, kick_of(x), tune)[0] for x in xs],
                            popsize=10)
    kick = kick_of(best)
    print(f"best gains: tuning starts {_fmt(score(env, kick, tune))}, "
          f"test starts {_fmt(score(env, kick, test))}")
    print("gains: " + ", ".join(f"{e} {g:+.3f}" for e, g in kick.gains.items()))
    env.close()
    if args.out:
        write_kick_file(args.out, args.kick, "tune_reach", lambda base, made_by: reach_toml(
            args.name, base, args.ref, args.span, kick.gains, made_by))


def _fmt(s: tuple[float, float, int]) -> str:
    return f"{s[0]:.2f} m (falls as 0), {s[1]:.2f} m, {s[2]} falls"


if __name__ == "__main__":
    main()
