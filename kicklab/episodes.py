"""Run whole kick episodes: one env, one kick, one seed -> one result row."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the result record stays light: importing it loads no physics
    from kicklab.env import KickEnv
    from kicklab.kicks import Kick
    from kicklab.scenario import CycleInfo


@dataclass
class EpisodeResult:
    """The outcome of one kick episode (ball end in the kick frame, m)."""

    seed: int
    distance: float
    direction_deg: float
    fell: bool
    stable_cycles: int
    ball_end: np.ndarray
    reward: float
    reward_terms: dict[str, float]
    desired_direction_deg: float
    desired_distance: float
    start_offset: np.ndarray
    invalid: str | None = None  #: why the physics guard rejected the episode (None: valid)


def run_episode(env: KickEnv, kick: Kick, seed: int,
                on_cycle: Callable[[CycleInfo], None] | None = None,
                options: dict | None = None) -> EpisodeResult:
    """Reset ``env`` with ``seed`` (and ``options``, see ``KickEnv.reset``), let ``kick`` act
    for the learning cycles, return the result."""
    env.scenario.hook = on_cycle
    try:
        obs, _ = env.reset(seed=seed, options=options)
        start = env.scenario.start_offset.copy()
        kick.reset(env.actions)
        cycle, done = 0, False
        while not done:
            obs, reward, done, _, info = env.step(kick.act(obs, cycle))
            cycle += 1
    finally:
        env.scenario.hook = None
    return EpisodeResult(seed, info["distance"], info["direction_deg"], info["fell"],
                         info["stable_cycles"], info["ball_end"], reward, info["reward_terms"],
                         info["desired_direction_deg"], info["desired_distance"], start,
                         info.get("invalid"))
