"""Choose an aim kick's distance curves by a grid search, one desired distance at a time.

    python -m benchmarks.tune_curve --start FILE [--grid 3 3.5 ... 9.5] [--shares 0 0.125 ...]
        [--episodes 60] [--test-episodes 300] [--processes 2] [--name NAME] [--out FILE]

An aim kick (``kicklab.kicks.reach``) sets how short it kicks by two curves over the desired
distance: the share of its ``[shorten]`` table (``aim_distances``) and, on a residual base
kick, the share of the base's residual (``residual_distances``).  For every desired distance
of ``--grid`` this plays each candidate -- a shorten share of ``--shares`` with the residual
off or on (0 or 1; on a base that is not a residual kick, only as it is) -- on ``--episodes``
seeds from 950,000,000 (the same seeds for every candidate at that distance), desired
directions -30..30 deg, the ``multidir`` profile's reward (a1 = 100, a2 = 25, no distance
credit on a fall), and keeps the best.  The kept choices become curves: the shorten share
linear between grid points whose residual choice agrees, both curves stepping half way
between points whose residual choice differs (a residual half on is a kick neither curve was
tried at), flat beyond the grid.  The start's aim tables play on every candidate.  Start and
result are measured on ``--test-episodes`` seeds from 960,000,000 (-30..30 deg, 3..10 m),
never tuned on, and the result is written as a kick file (``--out``).
"""

from __future__ import annotations

import argparse
import dataclasses
import multiprocessing as mp

import numpy as np

from benchmarks.search import write_kick_file
from benchmarks.tune_aim import (
    TEST_BAND,
    TEST_FIRST,
    TUNE_FIRST,
    aim_toml,
    describe,
    episode_rows,
)
from kicklab.env import make_env
from kicklab.kicks import load_kick
from kicklab.kicks.carried import unwrap
from kicklab.kicks.reach import ReachKick
from kicklab.kicks.residual import ResidualKick

GRID = (3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 7.5, 8.0, 8.5, 9.0, 9.5)
SHARES = (0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0)
FAR = 100.0  #: m: a constant curve runs from 0 to here
STEP = 0.01  #: m: half the width of a curve's step between two grid points

_worker: dict = {}


def constant(value: float) -> tuple[tuple[float, float], ...]:
    """A curve with one value at every distance."""
    return (0.0, value), (FAR, value)


def candidate(kick: ReachKick, share: float, residual: float | None) -> ReachKick:
    """``kick`` with a constant shorten share and (unless None) a constant residual share."""
    aim = dataclasses.replace(kick.aim, distances=constant(share),
                              residual=None if residual is None else constant(residual))
    return ReachKick(kick.name, kick.base, {}, 0.5, 0.5, aim=aim)


def curves(grid, choices) -> tuple[tuple, tuple | None]:
    """(shorten curve, residual curve or None) through the (share, residual) ``choices`` at
    ``grid``'s distances; both step half way between points whose residual choice differs."""
    short, resid = [(grid[0], choices[0][0])], [(grid[0], choices[0][1])]
    for (d0, (s0, r0)), (d1, (s1, r1)) in zip(zip(grid, choices), zip(grid[1:], choices[1:])):
        if r0 != r1:
            mid = (d0 + d1) / 2
            short += [(mid - STEP, s0), (mid + STEP, s1)]
            resid += [(mid - STEP, r0), (mid + STEP, r1)]
        short.append((d1, s1))
        resid.append((d1, r1))
    return tuple(short), (None if choices[0][1] is None else tuple(resid))


def _init(start: str, grid) -> None:
    """One worker: the start kick and an env per grid distance (and one for the test band)."""
    kick = _worker["kick"] = load_kick(start)
    _worker["envs"] = {d: make_env(kick.robot, "multidir", directions=TEST_BAND,
                                   distances=(d, d), fall_credit=0.0) for d in grid}
    _worker["test"] = make_env(kick.robot, "multidir", directions=TEST_BAND,
                               distances=(3.0, 10.0), fall_credit=0.0)


def _rows(job: tuple) -> list[tuple]:
    """tune_aim's rows (reward, fell, kicked, desired deg, distance, desired m) of one job:
    (distance or None for the test band, share, residual, seeds, aim or None for the start)."""
    distance, share, residual, seeds, aim = job
    kick = _worker["kick"]
    if aim is not None:
        kick = ReachKick(kick.name, kick.base, {}, 0.5, 0.5, aim=aim)
    elif share is not None:
        kick = candidate(kick, share, residual)
    env = _worker["test"] if distance is None else _worker["envs"][distance]
    return episode_rows(env, kick, seeds)


def run_jobs(pool, jobs: list[tuple], processes: int) -> list[np.ndarray]:
    """Rows per job, each job's seeds split across the processes."""
    split = [(*j[:3], j[3][i::processes], j[4]) for j in jobs for i in range(processes)]
    parts = pool.map(_rows, split)
    return [np.array([r for p in parts[k * processes:(k + 1) * processes] for r in p])
            for k in range(len(jobs))]


def at_distance(rows: np.ndarray) -> str:
    """Mean reward, falls, distance kicked and direction error of one grid distance's rows."""
    up = rows[:, 1] == 0
    return (f"reward {rows[:, 0].mean():.2f}, falls {100 * (1 - up.mean()):.1f}%, distance "
            f"{rows[up, 4].mean():.2f} m (sd {rows[up, 4].std():.2f}), direction error "
            f"{np.mean(np.abs(rows[up, 2] - rows[up, 3])):.1f} deg")


def main() -> None:
    """Search every grid distance, print the choices, measure, write the file."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--start", required=True, help="the aim kick file whose curves to choose")
    ap.add_argument("--grid", nargs="+", type=float, default=list(GRID))
    ap.add_argument("--shares", nargs="+", type=float, default=list(SHARES))
    ap.add_argument("--episodes", type=int, default=60)
    ap.add_argument("--test-episodes", type=int, default=300)
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--name", default="ppo-aim-curve")
    ap.add_argument("--out", default="")
    args = ap.parse_args()
    grid = sorted(set(args.grid))
    if min(args.episodes, args.test_episodes, args.processes) < 1 or len(grid) < 2 \
            or grid[0] <= 0 or any(not 0 <= s <= 1 for s in args.shares):
        ap.error("--episodes/--test-episodes/--processes must be >= 1, --grid two or more "
                 "distances > 0, --shares in 0..1")
    start = load_kick(args.start)
    if not isinstance(unwrap(start), ReachKick):
        ap.error(f"--start {args.start}: not an aim (reach) kick file")
    residuals = (0.0, 1.0) if isinstance(unwrap(start.base), ResidualKick) else (None,)
    tune = list(range(TUNE_FIRST, TUNE_FIRST + args.episodes))
    test = list(range(TEST_FIRST, TEST_FIRST + args.test_episodes))
    options = [(s, r) for r in residuals for s in args.shares]
    choices = []
    with mp.get_context("forkserver").Pool(args.processes, _init, (args.start, grid)) as pool:
        before = run_jobs(pool, [(None, None, None, test, None)], args.processes)[0]
        print(f"start ({args.start}): test seeds (-30..30 deg): {describe(before)}", flush=True)
        for d in grid:
            rows = run_jobs(pool, [(d, s, r, tune, None) for s, r in options], args.processes)
            scores = [r[:, 0].mean() for r in rows]
            k = int(np.argmax(scores))
            choices.append(options[k])
            print(f"  {d:4.1f} m: shorten share {options[k][0]:.3f}, residual "
                  f"{options[k][1]}: {at_distance(rows[k])}", flush=True)
        short, resid = curves(grid, choices)
        aim = dataclasses.replace(start.aim, distances=short, residual=resid)
        after = run_jobs(pool, [(None, None, None, test, aim)], args.processes)[0]
        print(f"result: test seeds (-30..30 deg): {describe(after)}")
    if args.out:
        kick_ref = str(start.base_path)
        write_kick_file(args.out, kick_ref, "tune_curve",
                        lambda base, made_by: aim_toml(args.name, base, aim, made_by,
                                                         "benchmarks/tune_curve.py"))


if __name__ == "__main__":
    main()
