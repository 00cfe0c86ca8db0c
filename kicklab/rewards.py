"""Reward terms of the kick tasks (paper section IV-C) as small pure functions.

The environment sums ``weights[name] * term`` and reports every term in
``info["reward_terms"]``.  ``s`` is the number of stable cycles after the
trigger (88 when the robot did not fall).
"""

from __future__ import annotations

import math

STABLE_CYCLES = 88

STRAIGHT_WEIGHTS = {"forward": 1.0, "lateral": 1.0, "fall": 1.0}
MULTIDIR_WEIGHTS = {"accuracy": 100.0, "fall": 25.0}
#: the desired direction (rad) and distance (m) a straight kick sees in its observation
STRAIGHT_DIRECTION, STRAIGHT_DISTANCE = 0.0, 20.0


def fall_term(stable_cycles: int) -> float:
    """-(1 - s/88): 0 for a kick that stays up, -1 for a fall at the trigger."""
    return -(1.0 - min(stable_cycles, STABLE_CYCLES) / STABLE_CYCLES)


def straight_terms(ball_end: tuple[float, float], stable_cycles: int) -> dict[str, float]:
    """Straight kick: x - |y| - (1 - s/88) as the terms forward, lateral, fall."""
    x, y = ball_end
    return {"forward": float(x), "lateral": -abs(float(y)), "fall": fall_term(stable_cycles)}


def target_point(direction: float, distance: float) -> tuple[float, float]:
    """The desired ball end for a direction (rad, + = left) and distance (m)."""
    return distance * math.cos(direction), distance * math.sin(direction)


def multidir_terms(ball_end: tuple[float, float], direction: float, distance: float,
                   stable_cycles: int) -> dict[str, float]:
    """Multi-directional kick: (d0 - d)/d0 and -(1 - s/88), weighted a1 = 100, a2 = 25."""
    tx, ty = target_point(direction, distance)
    d = math.hypot(ball_end[0] - tx, ball_end[1] - ty)
    return {"accuracy": (distance - d) / distance, "fall": fall_term(stable_cycles)}


def credit_on_fall(terms: dict[str, float], fell: bool, credit: float) -> dict[str, float]:
    """Scale every term but ``fall`` by ``credit`` when the robot fell (1 = the paper's reward)."""
    if not fell or credit == 1.0:
        return dict(terms)
    return {k: (v if k == "fall" else credit * v) for k, v in terms.items()}


def total(terms: dict[str, float], weights: dict[str, float]) -> float:
    """Weighted sum of the reward terms."""
    return float(sum(weights[name] * value for name, value in terms.items()))
