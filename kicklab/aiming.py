"""How well a multi-directional kick follows its inputs, over episode results."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kicklab.episodes import EpisodeResult


def aim_slope(desired: np.ndarray, kicked: np.ndarray) -> float:
    """Least-squares slope of the kicked over the desired value (1 = follows it exactly;
    nan for fewer than two distinct desired values)."""
    desired, kicked = np.asarray(desired, dtype=float), np.asarray(kicked, dtype=float)
    x = desired - desired.mean() if desired.size else desired
    denom = float(np.dot(x, x))
    return float(np.dot(x, kicked - kicked.mean()) / denom) if denom > 0 else math.nan


@dataclass(frozen=True)
class AimFit:
    """Mean reward, falls and how the kicks without a fall follow the desired target."""

    kicks: int
    reward_mean: float
    falls_per_100: float
    direction_slope: float  #: kicked over desired direction (1 = follows it)
    distance_slope: float  #: kicked over desired distance (1 = follows it)
    direction_error_deg: float  #: mean |kicked - desired direction|


def aim_fit(results: list[EpisodeResult]) -> AimFit:
    """The ``AimFit`` of some episodes (nan where there is nothing to measure)."""
    up = [r for r in results if not r.fell]
    want_dir = np.array([r.desired_direction_deg for r in up])
    kicked_dir = np.array([r.direction_deg for r in up])
    error = float(np.mean(np.abs(kicked_dir - want_dir))) if up else math.nan
    return AimFit(
        kicks=len(results),
        reward_mean=float(np.mean([r.reward for r in results])) if results else math.nan,
        falls_per_100=100.0 * (1 - len(up) / len(results)) if results else math.nan,
        direction_slope=aim_slope(want_dir, kicked_dir),
        distance_slope=aim_slope(np.array([r.desired_distance for r in up]),
                                 np.array([r.distance for r in up])),
        direction_error_deg=error)
