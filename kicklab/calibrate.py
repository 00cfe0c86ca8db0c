"""Calibrate a multi-directional kick: fit the command it should be given, from sample kicks.

The kick plays on ``seeds`` start states with every command (desired direction, distance)
of a grid -- each an engine scenario that fixes the desired target, so every command of a
seed starts from the same state -- and ``kicklab.kicks.calibrated.CommandModel`` is fitted
(per command, the ball end from the first observation's features).  The calibrated kick
file is the kick with the model, which then picks the command for each kick.  Seeds
``FIT_SEED`` upward serve fitting only: training, monitoring and the held-out evaluation
use others.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from kicklab.aiming import AimFit, aim_fit
from kicklab.episodes import EpisodeResult
from kicklab.errors import KicklabError
from kicklab.evaluation import (
    EVAL_DIRECTIONS,
    EVAL_DISTANCES,
    MONITOR_SEED,
    KickInfo,
    Scenario,
    Trial,
    kick_info,
    play_kicks,
    play_trials,
)
from kicklab.evaluation import held_out as seeds_from
from kicklab.kickstats import Summary, summarise

FIT_SEED = 600_000_000
DIRECTIONS = (-30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0)
DISTANCES = (3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 7.0, 8.0, 9.0, 10.0)


def check_source(ref: str, trust: bool = False) -> KickInfo:
    """The engine's view of the kick to calibrate: a multi-directional kick not calibrated
    already (else a KicklabError)."""
    from kicklab.kicks import kick_task, load_kick
    from kicklab.kicks.calibrated import CalibratedKick
    from kicklab.kicks.carried import unwrap

    kick = load_kick(ref, trust=trust)
    if kick_task(kick) != "multidir":
        raise KicklabError(f"{ref} is not a multi-directional kick")
    if isinstance(unwrap(kick), CalibratedKick):
        raise KicklabError(f"{ref} is calibrated already; calibrate the kick it calibrates "
                           f"({kick.meta['calibration'].get('from')})")
    return kick_info(ref, kick.robot, trust)


def commands_of(directions: Sequence[float], distances: Sequence[float]
                ) -> list[tuple[float, float]]:
    """Every (direction deg, distance m) of the grid, directions outer."""
    return [(float(a), float(d)) for a in directions for d in distances]


def first_features(robot: str, seeds: Sequence[int], commands: Sequence[tuple[float, float]],
                   features: Sequence[str]) -> np.ndarray:
    """(seeds x commands, F): the model's features in each sample's first observation (the
    env reset of the seed, the command in its direction and distance entries)."""
    from kicklab.env import make_env
    from kicklab.kicks.calibrated import commanded, feature_columns
    from kicklab.layout import task_columns
    from kicklab.robot import get_robot

    columns, task = feature_columns(robot, features), task_columns(get_robot(robot))
    env = make_env(robot, "multidir", directions=EVAL_DIRECTIONS, distances=EVAL_DISTANCES)
    rows = []
    try:
        for seed in seeds:
            obs, _ = env.reset(seed=seed)
            rows += [commanded(obs, task, np.array(c))[columns] for c in commands]
    finally:
        env.close()
    return np.array(rows, dtype=np.float64).reshape(len(seeds) * len(commands), len(columns))


def sample_trials(info: KickInfo, seeds: Sequence[int],
                  commands: Sequence[tuple[float, float]]) -> list[Trial]:
    """One trial per (seed, command), seeds outer: the command is the scenario's target."""
    return [Trial(info, Scenario(s, direction_deg=a, distance=d))
            for s in seeds for a, d in commands]


def collect_samples(info: KickInfo, seeds: Sequence[int],
                    commands: Sequence[tuple[float, float]], features: Sequence[str],
                    workers: int = 2,
                    on_result: Callable[[int, EpisodeResult], None] | None = None):
    """The ``CommandSamples`` of every seed and command (a KicklabError if interrupted)."""
    from kicklab.kicks.calibrated import CommandSamples

    out = play_trials(sample_trials(info, seeds, commands), workers, on_result=on_result)
    if out.interrupted:
        raise KicklabError(f"interrupted after {len(out.of(range(len(out.trials))))} of "
                           f"{len(out.trials)} sample kicks; nothing written")
    rows: list[EpisodeResult] = out.results  # every trial was played
    return CommandSamples(
        np.array([(r.desired_direction_deg, r.desired_distance) for r in rows], np.float64),
        first_features(info.robot, seeds, commands, features),
        np.array([r.ball_end[:2] for r in rows], np.float64),
        np.array([r.fell for r in rows], bool), np.array([r.reward for r in rows], np.float64))


def check_samples(samples, robot: str, features: Sequence[str]) -> None:
    """Samples loaded from a file must hold as many features as ``features`` name."""
    from kicklab.kicks.calibrated import feature_columns

    width = len(feature_columns(robot, features))
    if samples.features.shape[1] != width:
        raise KicklabError(f"the samples hold {samples.features.shape[1]} features, "
                           f"--features {' '.join(features)} are {width}")


@dataclass(frozen=True)
class Check:
    """A kick's figures on monitoring seeds of the evaluation band."""

    ref: str
    summary: Summary
    aim: AimFit


def check(infos: Sequence[KickInfo], n: int, workers: int = 2,
          on_result: Callable[[int, EpisodeResult], None] | None = None) -> list[Check]:
    """Each kick on the same ``n`` monitoring seeds (desired -30..30 deg, 3..10 m)."""
    per_kick, _ = play_kicks(list(infos), seeds_from(n, MONITOR_SEED), workers=workers,
                             on_result=on_result)
    return [Check(i.ref, summarise(r, True), aim_fit(r)) for i, r in zip(infos, per_kick)]
