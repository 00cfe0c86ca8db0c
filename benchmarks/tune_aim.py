"""Find aim offsets for a straight kick by CMA-ES on the multi-directional task.

    python -m benchmarks.tune_aim [--kick FILE] [--tables aim_left aim_right shorten]
        [--evals 600] [--episodes 40] [--test-episodes 300] [--sigma 0.05] [--seed 1]
        [--processes 2] [--out FILE]

Plays the straight kick (default the bundled ``ppo``'s own file, ``trained/ppo-straight-2/
kicks/update-00742.kick``) as a ``kicklab.kicks.reach.ReachKick`` with aim tables: every leg
joint's angle action moves by an offset that grows with the desired direction (``aim_left``
for a target to the left, ``aim_right`` to the right, full at 45 deg) and with how short the
desired distance is (``shorten``, full at 3 m, none at 10 m).  CMA-ES searches the gains
(14 per table) for the mean multi-directional reward of the ``multidir`` profile's task
(-45..45 deg, 3..10 m, a1 = 100, a2 = 25, no distance credit on a fall) on ``--episodes``
seeds from 950,000,000, the same seeds for every candidate; the best candidate and the final
CMA-ES mean are then measured on ``--test-episodes`` seeds from 960,000,000, never tuned on,
on the evaluation band (-30..30 deg, as ``benchmarks/trained_kicks.py`` scores), and the
highest of them and the start is kept.  Before and after are printed, with how well the
kick follows its inputs, and the kept gains are written as a kick file
(``--out``) that ``load_kick``, ``kicklab eval`` and ``kicklab train --init`` read.
A ``--start`` file's other fields (``aim_full``, ``aim_distances``, ``residual_distances``)
are kept and written out with the gains.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing as mp

import numpy as np

from benchmarks.search import (
    add_search_options,
    cma_search,
    search_options_ok,
    write_kick_file,
)
from benchmarks.trained_kicks import aim_slope
from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.kicks import load_kick
from kicklab.kicks.carried import unwrap
from kicklab.kicks.reach import (
    AIM_TABLES,
    MAX_GAIN,
    SPEED_SUFFIX,
    WINDOW_MARK,
    Aim,
    ReachKick,
    is_curve,
    split_entry,
)
from kicklab.robot import get_robot

TUNE_FIRST, TEST_FIRST = 950_000_000, 960_000_000
DEFAULT_KICK = "trained/ppo-straight-2/kicks/update-00742.kick"
TUNE_BAND, TEST_BAND = (-45.0, 45.0), (-30.0, 30.0)
DISTANCES = (3.0, 10.0)

_worker: dict = {}


def entries(robot: str, legs: str, kinds: str) -> list[str]:
    """Gain keys of one table: leg joints of ``legs`` (right/left/both), their angle and/or
    max-speed entries (``kinds``: angle/speed/both)."""
    joints = [j.effector for j in get_robot(robot).joints if j.group == "leg"
              and (legs == "both" or j.effector[0] == legs[0])]
    keys = []
    for eff in joints:
        keys += ([eff] if kinds in ("angle", "both") else []) \
            + ([eff + SPEED_SUFFIX] if kinds in ("speed", "both") else [])
    return keys


def aim_kick(base, layout: list[tuple[str, str]], x: np.ndarray, start: Aim,
             name: str = "ppo-aim") -> ReachKick:
    """``start``'s tables with the (table, key) entries of ``layout`` set from ``x``, each
    clipped to the +-MAX_GAIN a kick file allows (so the kick tuned is the kick written)."""
    tables = {t: dict(getattr(start, t)) for t in AIM_TABLES}
    for (table, key), g in zip(layout, np.clip(np.asarray(x, dtype=float), -MAX_GAIN, MAX_GAIN)):
        tables[table][key] = float(g)
    return ReachKick(name, base, {}, 0.5, 0.5, aim=dataclasses.replace(start, **tables))


def _init(kick_ref: str, layout: list[tuple[str, str]], start: Aim) -> None:
    """One worker process: its own env per band and its own copy of the base kick."""
    _worker["base"] = load_kick(kick_ref)
    _worker["layout"], _worker["start"] = layout, start
    _worker["envs"] = {band: make_env(_worker["base"].robot, "multidir", directions=band,
                                      distances=DISTANCES, fall_credit=0.0)
                       for band in (TUNE_BAND, TEST_BAND)}


def _rows(job: tuple) -> list[tuple]:
    """``episode_rows`` of one candidate on one band's seeds."""
    x, band, seeds = job
    kick = aim_kick(_worker["base"], _worker["layout"], x, _worker["start"])
    return episode_rows(_worker["envs"][band], kick, seeds)


def episode_rows(env, kick, seeds) -> list[tuple]:
    """(reward, fell, kicked deg, desired deg, distance, desired distance) of ``kick`` per
    seed in ``env``."""
    out = []
    for s in seeds:
        r = run_episode(env, kick, s)
        out.append((r.reward, r.fell, r.direction_deg, r.desired_direction_deg, r.distance,
                    r.desired_distance))
    return out


def evaluate(pool, x_list: list[np.ndarray], band, seeds: list[int],
             processes: int) -> list[np.ndarray]:
    """The rows of each candidate on ``seeds``, the seeds split across the processes."""
    jobs = [(x, band, seeds[i::processes]) for x in x_list for i in range(processes)]
    parts = pool.map(_rows, jobs)
    return [np.array([r for p in parts[k * processes:(k + 1) * processes] for r in p])
            for k in range(len(x_list))]


def keep_best(options: list[tuple[str, np.ndarray, np.ndarray]]) -> tuple[str, np.ndarray]:
    """(label, gains) of the option with the highest mean test reward; the first wins ties.
    Each option is (label, gains, its test rows)."""
    label, gains, _ = max(options, key=lambda o: o[2][:, 0].mean())  # max keeps the first
    return label, gains


def describe(rows: np.ndarray) -> str:
    """Mean reward, falls and aim slopes of ``_rows``."""
    up = rows[:, 1] == 0
    d_slope = aim_slope(rows[up, 3], rows[up, 2])
    l_slope = aim_slope(rows[up, 5], rows[up, 4])
    err = np.mean(np.abs(rows[up, 2] - rows[up, 3]))
    return (f"reward {rows[:, 0].mean():.2f}, falls {100 * (1 - up.mean()):.1f}%, direction "
            f"slope {d_slope:.2f}, distance slope {l_slope:.2f}, direction error {err:.1f} deg")


def aim_toml(name: str, base: str, aim: Aim, made_by: str,
             by: str = "benchmarks/tune_aim.py") -> str:
    """The kick file for these gains (found by the script ``by``)."""
    lines = [f"# Aim offsets for {base}, found by {by}.",
             f"name = {json.dumps(name)}", f"base = {json.dumps(base)}",
             f"aim_full = {aim.full_deg!r}",
             f"aim_distances = {spec_toml(aim.distances)}"]
    if aim.residual is not None:
        lines.append(f"residual_distances = {spec_toml(aim.residual)}")
    lines.append(f"made_by = {json.dumps(made_by)}")
    for table in AIM_TABLES:
        gains = {k: g for k, g in getattr(aim, table).items() if round(g, 4)}
        if gains:
            lines += ["", f"[{table}]"] + [f"{_toml_key(k)} = {round(g, 4)!r}"
                                           for k, g in gains.items()]
    return "\n".join(lines) + "\n"


def spec_toml(spec) -> str:
    """A distance field as TOML: ``[lo, hi]`` or a curve ``[[m, value], ...]``."""
    if is_curve(spec):
        return "[" + ", ".join(f"[{d!r}, {v!r}]" for d, v in spec) + "]"
    return f"[{spec[0]!r}, {spec[1]!r}]"


def _window_ok(key: str) -> bool:
    try:
        split_entry(key)
    except ValueError:
        return False
    return True


def _toml_key(key: str) -> str:
    """A gain key as a TOML key: bare, or quoted when it has a cycle window (``rle2@4-8``)."""
    return key if WINDOW_MARK not in key else json.dumps(key)


def main() -> None:
    """Tune, print before/after on tuning and test seeds, write the file."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kick", default=DEFAULT_KICK, help="the straight kick to aim")
    ap.add_argument("--start", default="", help="an aim kick file to start from (its base is "
                    "the kick; its gains are kept for the entries not tuned)")
    ap.add_argument("--tables", nargs="+", default=list(AIM_TABLES), choices=AIM_TABLES)
    ap.add_argument("--legs", default="both", choices=("right", "left", "both"))
    ap.add_argument("--entries", default="angle", choices=("angle", "speed", "both"))
    ap.add_argument("--keys", nargs="+", default=None,
                    help="tune only these gain keys per table (e.g. rle2 lle2 rle4_speed "
                    "rle2@4-8), instead of --legs/--entries")
    ap.add_argument("--distances", nargs=2, type=float, default=DISTANCES,
                    help="shorten applies in full at the first (m), not at all from the second")
    ap.add_argument("--processes", type=int, default=2)
    add_search_options(ap, evals=600, episodes=40, test_episodes=300, sigma=0.05, seed=1,
                       name="ppo-aim")
    args = ap.parse_args()
    if not search_options_ok(args) or args.processes < 1 \
            or not 0 < args.distances[0] < args.distances[1]:
        ap.error("--evals/--episodes/--test-episodes/--processes must be >= 1, --sigma > 0, "
                 "--distances LO HI with 0 < LO < HI")
    if args.start:
        first = load_kick(args.start)
        if not isinstance(unwrap(first), ReachKick):
            ap.error(f"--start {args.start}: not an aim (reach) kick file")
        kick_ref, start = str(first.base_path), first.aim
    else:
        kick_ref, start = args.kick, Aim(distances=tuple(args.distances))
    base = load_kick(kick_ref)
    keys = args.keys or entries(base.robot, args.legs, args.entries)
    legal = set(entries(base.robot, "both", "both"))
    bad = [k for k in keys if k.partition(WINDOW_MARK)[0] not in legal or not _window_ok(k)]
    if bad:
        ap.error(f"--keys: {bad[0]} is not a leg joint's angle or _speed entry (with an "
                 "optional cycle window @A-B)")
    layout = [(t, k) for t in dict.fromkeys(args.tables) for k in dict.fromkeys(keys)]
    x0 = np.array([getattr(start, t).get(k, 0.0) for t, k in layout])
    tune = list(range(TUNE_FIRST, TUNE_FIRST + args.episodes))
    test = list(range(TEST_FIRST, TEST_FIRST + args.test_episodes))
    ctx = mp.get_context("forkserver")
    with ctx.Pool(args.processes, _init, (kick_ref, layout, start)) as pool:
        before = evaluate(pool, [x0], TEST_BAND, test, args.processes)[0]
        print(f"start ({kick_ref}{' + ' + args.start if args.start else ''}), {len(layout)} "
              f"gains: tuning seeds "
              f"{describe(evaluate(pool, [x0], TUNE_BAND, tune, args.processes)[0])}",
              flush=True)
        print(f"  test seeds (-30..30 deg): {describe(before)}", flush=True)
        best, _, mean = cma_search(
            x0, args.sigma, args.seed, args.evals,
            lambda xs: [r[:, 0].mean() for r in evaluate(pool, xs, TUNE_BAND, tune,
                                                         args.processes)])
        after = evaluate(pool, [best, mean], TEST_BAND, test, args.processes)
        print(f"best candidate: test seeds (-30..30 deg): {describe(after[0])}")
        print(f"CMA-ES mean:    test seeds (-30..30 deg): {describe(after[1])}")
    label, pick = keep_best([("best candidate", best, after[0]), ("CMA-ES mean", mean, after[1]),
                             ("start (no candidate beat it)", x0, before)])
    print(f"kept the {label}")
    kick = aim_kick(base, layout, pick, start, args.name)
    for t in AIM_TABLES:
        gains = getattr(kick.aim, t)
        if gains:
            print(f"{t}: " + ", ".join(f"{e} {g:+.3f}" for e, g in gains.items()))
    if args.out:
        write_kick_file(args.out, kick_ref, "tune_aim",
                        lambda base, made_by: aim_toml(args.name, base, kick.aim, made_by))


if __name__ == "__main__":
    main()
