"""Find a reach correction for a straight kick by CMA-ES on the starts it misses.

The kick plays as a ``kicklab.kicks.reach.ReachKick``: for a ball more than ``ref`` m ahead
of the torso, every leg joint's angle action moves by gain * ramp on all 18 cycles.  CMA-ES
searches the leg joints' gains for the mean distance (0 for a kick that falls) on far starts
(ramp >= ``MIN_RAMP``, seeds from ``TUNE_SEED``); the best candidate is then measured on
other far starts (seeds from ``TEST_SEED``), never tuned on.  The result is a reach kick
file (``reach_toml``) that ``load_kick`` and ``kicklab train --init`` read.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from kicklab.episodes import EpisodeResult
from kicklab.errors import KicklabError
from kicklab.evaluation import KickInfo, Scenario, kick_info
from kicklab.tuning.search import (
    Report,
    base_ref,
    candidate_folder,
    check_counts,
    cma_search,
    play_groups,
    quiet,
    write_candidate,
)

TUNE_SEED, TEST_SEED = 930_000_000, 940_000_000
MIN_RAMP = 0.3  #: a far start: the correction is at least this share of its gain
DEFAULT_KICK = "trained/ppo-straight-1/kicks/update-01565.kick"


@dataclass(frozen=True)
class ReachSearch:
    """What the reach search does (the ``kicklab tune reach`` options)."""

    kick: str = DEFAULT_KICK
    ref: float = 0.225  #: m ahead where the ramp starts
    span: float = 0.05  #: m over which it reaches 1
    evals: int = 150
    episodes: int = 40  #: far starts per candidate
    test_episodes: int = 60
    sigma: float = 0.08
    seed: int = 3
    name: str = "ppo-reach"
    workers: int = 2


@dataclass(frozen=True)
class Distances:
    """A kick's figures on some starts."""

    with_falls_as_zero: float  #: mean distance, a kick that fell counting 0
    mean: float
    falls: int

    def __str__(self) -> str:
        return (f"{self.with_falls_as_zero:.2f} m (falls as 0), {self.mean:.2f} m, "
                f"{self.falls} falls")


@dataclass(frozen=True)
class ReachResult:
    """Before and after on the tuning and the test starts, and the gains found."""

    before: tuple[Distances, Distances]
    after: tuple[Distances, Distances]
    gains: dict[str, float]


def distances(rows: list[EpisodeResult]) -> Distances:
    """The ``Distances`` of some episodes."""
    return Distances(float(np.mean([0.0 if r.fell else r.distance for r in rows])),
                     float(np.mean([r.distance for r in rows])), sum(r.fell for r in rows))


def reach_toml(name: str, base: str, ref: float, span: float, gains: dict[str, float],
               made_by: str) -> str:
    """The reach kick file for these gains."""
    lines = [f"# A reach correction for {base}, found by kicklab tune reach.",
             f"name = {json.dumps(name)}", f"base = {json.dumps(base)}", f"reach_ref = {ref!r}",
             f"reach_span = {span!r}", f"made_by = {json.dumps(made_by)}", "[gain]"]
    lines += [f"{eff} = {round(g, 4)!r}" for eff, g in gains.items()]
    return "\n".join(lines) + "\n"


def check_search(s: ReachSearch) -> None:
    """Counts at least 1, a positive step size, ref and span in 0..1 m."""
    check_counts(evals=s.evals, episodes=s.episodes, test_episodes=s.test_episodes,
                 workers=s.workers)
    if s.sigma <= 0 or not (0 < s.ref < 1 and 0 < s.span < 1):
        raise KicklabError("--sigma must be > 0, --ref and --span in 0..1 m")
    kick_info(s.kick)  # a kick that does not load: its one-line reason


def leg_joints(robot: str) -> list[str]:
    """The effectors of the robot's leg joints (the gains' keys)."""
    from kicklab.robot import get_robot

    return [j.effector for j in get_robot(robot).joints if j.group == "leg"]


def far_seeds(info: KickInfo, s: ReachSearch, first: int, n: int) -> list[int]:
    """The first ``n`` seeds from ``first`` whose start puts the ball far ahead (resets of
    the straight env only: no kick is played)."""
    from kicklab.env import make_env
    from kicklab.kicks import load_kick
    from kicklab.kicks.reach import ReachKick

    probe = ReachKick("probe", load_kick(info.ref, info.robot), {}, s.ref, s.span)
    env = make_env(info.robot, "straight")
    out, seed = [], first
    try:
        while len(out) < n:
            obs, _ = env.reset(seed=seed)
            if probe.ramp(obs) >= MIN_RAMP:
                out.append(seed)
            seed += 1
    finally:
        env.close()
    return out


def tune_reach(s: ReachSearch, report: Report = quiet) -> ReachResult:
    """Tune the gains; before and after on the tuning and the test starts."""
    check_search(s)
    info = kick_info(s.kick)
    legs = leg_joints(info.robot)
    tune = [Scenario(x) for x in far_seeds(info, s, TUNE_SEED, s.episodes)]
    test = [Scenario(x) for x in far_seeds(info, s, TEST_SEED, s.test_episodes)]
    base = base_ref(s.kick)

    def play(gain_sets, scenario_sets, stage) -> list[list[EpisodeResult]]:
        with candidate_folder() as folder:
            infos = [KickInfo(write_candidate(folder, i, reach_toml(
                s.name, base, s.ref, s.span, dict(zip(legs, map(float, g))), "")),
                info.robot, "straight") for i, g in enumerate(gain_sets)]
            return play_groups([(i, sc, {}) for i in infos for sc in scenario_sets],
                               s.workers, report, stage)

    tune0, test0 = play_groups([(info, tune, {}), (info, test, {})], s.workers, report,
                               "the base kick")
    best, _, _ = cma_search(np.zeros(len(legs)), s.sigma, s.seed, s.evals,
                            lambda xs: [distances(r).with_falls_as_zero
                                        for r in play(xs, [tune], "candidates")],
                            report, popsize=10)
    tune1, test1 = play([best], [tune, test], "the best gains")
    gains = {e: round(float(g), 4) for e, g in zip(legs, best)}
    return ReachResult((distances(tune0), distances(test0)),
                       (distances(tune1), distances(test1)), gains)
