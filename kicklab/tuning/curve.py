"""Choose an aim kick's distance curves by a grid search, one desired distance at a time.

An aim kick (``kicklab.kicks.reach``) sets how short it kicks by two curves over the desired
distance: the share of its ``[shorten]`` table (``aim_distances``) and, on a residual base
kick, the share of the base's residual (``residual_distances``).  For every desired distance
of the grid each candidate -- a shorten share with the residual off or on (0 or 1; on a base
that is not a residual kick, only as it is) -- plays on seeds from ``TUNE_SEED`` (the same
seeds for every candidate), desired directions -30..30 deg, no distance credit on a fall,
and the best is kept.  The kept choices become curves (``curves``).  Start and result are
measured on seeds from ``TEST_SEED`` (-30..30 deg, 3..10 m), never tuned on.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kicklab.aiming import AimFit, aim_fit
from kicklab.episodes import EpisodeResult
from kicklab.errors import KicklabError
from kicklab.evaluation import KickInfo, Scenario
from kicklab.kicks.reach import Aim
from kicklab.tuning.aim import TEST_BAND, TEST_SEED, TUNE_SEED, aim_toml, band_env
from kicklab.tuning.search import (
    Report,
    base_ref,
    candidate_folder,
    check_counts,
    play_groups,
    quiet,
    write_candidate,
)

GRID = (3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 7.5, 8.0, 8.5, 9.0, 9.5)
SHARES = (0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0)
FAR = 100.0  #: m: a constant curve runs from 0 to here
STEP = 0.01  #: m: half the width of a curve's step between two grid points


@dataclass(frozen=True)
class CurveSearch:
    """What the curve search does (the ``kicklab tune curve`` options)."""

    start: str
    grid: tuple[float, ...] = GRID
    shares: tuple[float, ...] = SHARES
    episodes: int = 60
    test_episodes: int = 300
    name: str = "ppo-aim-curve"
    workers: int = 2


@dataclass(frozen=True)
class Choice:
    """The candidate kept at one desired distance, and its figures there."""

    distance: float
    share: float
    residual: float | None
    reward: float
    falls_per_100: float
    kicked_mean: float  #: mean distance of the kicks without a fall, m
    kicked_sd: float
    direction_error_deg: float


@dataclass(frozen=True)
class CurveResult:
    """The start's and the result's figures, the choices and the resulting aim."""

    base: str  #: the start's base kick (the written file's base)
    start_test: AimFit
    choices: list[Choice]
    result_test: AimFit
    aim: Aim


def constant(value: float) -> tuple[tuple[float, float], ...]:
    """A curve with one value at every distance."""
    return (0.0, value), (FAR, value)


def candidate(aim: Aim, share: float, residual: float | None) -> Aim:
    """``aim`` with a constant shorten share and (unless None) a constant residual share."""
    return dataclasses.replace(aim, distances=constant(share),
                               residual=None if residual is None else constant(residual))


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


def choice(distance: float, option: tuple[float, float | None],
           rows: list[EpisodeResult]) -> Choice:
    """The ``Choice`` of one option's episodes at one desired distance."""
    up = [r.distance for r in rows if not r.fell]
    fit = aim_fit(rows)
    return Choice(distance, option[0], option[1], fit.reward_mean, fit.falls_per_100,
                  float(np.mean(up)) if up else float("nan"),
                  float(np.std(up)) if up else float("nan"), fit.direction_error_deg)


def check_search(s: CurveSearch) -> list[float]:
    """The sorted grid; counts at least 1, two or more distances > 0, shares in 0..1."""
    check_counts(episodes=s.episodes, test_episodes=s.test_episodes, workers=s.workers)
    grid = sorted(set(s.grid))
    if len(grid) < 2 or grid[0] <= 0 or not s.shares or any(not 0 <= v <= 1 for v in s.shares):
        raise KicklabError("--grid needs two or more distances > 0, --shares values in 0..1")
    start_kick(s.start)
    return grid


def start_kick(path: str):
    """The start aim kick (a KicklabError if it is not one)."""
    from kicklab.kicks import load_kick
    from kicklab.kicks.carried import unwrap
    from kicklab.kicks.reach import ReachKick

    kick = load_kick(path)
    if not isinstance(unwrap(kick), ReachKick):
        raise KicklabError(f"--start {path}: not an aim (reach) kick file")
    return kick


def tune_curve(s: CurveSearch, report: Report = quiet) -> CurveResult:
    """Search every grid distance; the choices, the curves and before/after."""
    from kicklab.kicks.carried import unwrap
    from kicklab.kicks.residual import ResidualKick

    grid = check_search(s)
    kick = start_kick(s.start)
    residuals = (0.0, 1.0) if isinstance(unwrap(kick.base), ResidualKick) else (None,)
    options = [(v, r) for r in residuals for v in s.shares]
    tune = [Scenario(TUNE_SEED + i) for i in range(s.episodes)]
    test = [Scenario(TEST_SEED + i) for i in range(s.test_episodes)]
    base, robot = base_ref(str(kick.base_path)), kick.robot
    test_env = band_env(TEST_BAND)

    def play(aims: Sequence[Aim], groups, stage) -> list[list[EpisodeResult]]:
        with candidate_folder() as folder:
            infos = [KickInfo(write_candidate(folder, i, aim_toml(s.name, base, a, "", zeros=True)),
                              robot, "multidir") for i, a in enumerate(aims)]
            return play_groups([(infos[k], sc, env) for k, sc, env in groups], s.workers,
                               report, stage)

    start_test = aim_fit(play([kick.aim], [(0, test, test_env)], "the start")[0])
    aims = [candidate(kick.aim, v, r) for v, r in options]
    groups = [(k, tune, band_env(TEST_BAND, (d, d))) for d in grid for k in range(len(aims))]
    rows = play(aims, groups, "the grid")
    choices = []
    for i, d in enumerate(grid):
        mine = rows[i * len(aims):(i + 1) * len(aims)]
        k = int(np.argmax([aim_fit(r).reward_mean for r in mine]))
        choices.append(choice(d, options[k], mine[k]))
    short, resid = curves(grid, [(c.share, c.residual) for c in choices])
    aim = dataclasses.replace(kick.aim, distances=short, residual=resid)
    result_test = aim_fit(play([aim], [(0, test, test_env)], "the result")[0])
    return CurveResult(str(kick.base_path), start_test, choices, result_test, aim)
