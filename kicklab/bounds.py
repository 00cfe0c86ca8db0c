"""What multi-directional reward a kick's distances allow at best (paper V-E's reward).

The multi-directional reward is 100 (d0 - d)/d0 - 25 (1 - s/88) for a desired ball end at
distance d0; a kick that goes exactly in the desired direction but only k < d0 far earns
100 k/d0.  ``oracle_reward`` aims every kick exactly and cuts it to each desired distance
(never lengthening it): the best mean reward kicks of these distances could reach if turning
cost nothing.  ``as_kicked_reward`` scores the kicks as they went (the floor a
multi-directional kick should beat), ``distance_only_reward`` keeps each kick's direction
but cuts it to the best length (a kick that follows the distance and does not aim), and
``needed_distance`` is the distance a kick must reach every time for a mean reward.
"""

from __future__ import annotations

import numpy as np

from kicklab.evaluation import EVAL_DISTANCES
from kicklab.rewards import MULTIDIR_WEIGHTS, fall_term

#: the issue's multi-directional reward target
TARGET = 75.0


def oracle_reward(distance: np.ndarray, stable: np.ndarray, fell: np.ndarray,
                  desired: np.ndarray) -> float:
    """Mean reward when each kick is aimed exactly and cut to at most each desired distance.

    A kick that fell gets only the fall term (the profiles give no distance credit on a fall).
    """
    reach = np.minimum(distance[:, None], desired[None, :]) / desired[None, :]
    return _mean_reward(reach, stable, fell)


def as_kicked_reward(ends: np.ndarray, stable: np.ndarray, fell: np.ndarray,
                     directions_deg: np.ndarray, desired: np.ndarray) -> float:
    """Mean reward of the kicks as they went (ball ends ``ends``, n x 2) against every desired
    (direction, distance) pair of the grid; a fall gets only its fall term."""
    th = np.radians(directions_deg)
    tx = (desired[None, :] * np.cos(th[:, None])).ravel()
    ty = (desired[None, :] * np.sin(th[:, None])).ravel()
    d0 = np.broadcast_to(desired[None, :], (len(th), len(desired))).ravel()
    miss = np.hypot(ends[:, 0:1] - tx[None, :], ends[:, 1:2] - ty[None, :])
    return _mean_reward((d0[None, :] - miss) / d0[None, :], stable, fell)


def distance_only_reward(distance: np.ndarray, kicked_deg: np.ndarray, stable: np.ndarray,
                         fell: np.ndarray, directions_deg: np.ndarray,
                         desired: np.ndarray, max_turn_deg: float = 0.0) -> float:
    """Mean reward when each kick keeps its own direction but its length is chosen at will
    (never longer than it went) for every desired (direction, distance) of the grid: what a
    kick that follows the desired distance and does not aim can reach.  With
    ``max_turn_deg`` each kick may also be turned by up to that much towards each target, for
    free: what a kick with that much aim could reach.  A fall gets only its fall term."""
    th = np.radians(directions_deg)[:, None] * np.ones_like(desired)[None, :]
    d0 = np.ones_like(th) * desired[None, :]
    turn = th.ravel()[None, :] - np.radians(kicked_deg)[:, None]
    limit = np.radians(max_turn_deg)
    turn = turn - np.clip(turn, -limit, limit)
    d0 = d0.ravel()[None, :]
    x = np.clip(d0 * np.cos(turn), 0.0, distance[:, None])
    miss = np.sqrt(np.maximum(d0 ** 2 + x ** 2 - 2 * d0 * x * np.cos(turn), 0.0))
    return _mean_reward((d0 - miss) / d0, stable, fell)


def _mean_reward(accuracy: np.ndarray, stable: np.ndarray, fell: np.ndarray) -> float:
    """Mean multidir reward of per-kick (rows) x per-target accuracies; a fall earns only its
    fall term."""
    fall = np.array([fall_term(int(s)) for s in stable])[:, None]
    accuracy = np.where(fell[:, None], 0.0, accuracy)
    return float((MULTIDIR_WEIGHTS["accuracy"] * accuracy
                  + MULTIDIR_WEIGHTS["fall"] * fall).mean())


def needed_distance(target: float = TARGET) -> float:
    """The distance a kick must reach every time, aimed exactly, for mean reward ``target``."""
    lo, hi = EVAL_DISTANCES
    desired = np.linspace(lo, hi, 7001)
    a, b = lo, hi
    for _ in range(60):
        mid = 0.5 * (a + b)
        mean = 100.0 * float(np.mean(np.minimum(mid, desired) / desired))
        a, b = (mid, b) if mean < target else (a, mid)
    return 0.5 * (a + b)
