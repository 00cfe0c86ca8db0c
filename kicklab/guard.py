"""The physics guard: notices a cycle that no real robot could produce.

A learner finds every glitch of a simulator and lives on it, so each cycle of a kick is
checked and the first that is not physical marks the episode *invalid*: a NaN in the
state; a joint past a stop by more than ``stop_overshoot_deg`` (SimSpark's stops bounce
and a joint overshoots by up to one cycle's travel at full speed, 7.0 deg, as recorded in
the real server; the guard allows 1 deg more); a joint angle jumping more than
``jump_deg`` in one cycle (a motor at full speed moves 7 deg); or a ball faster than any
foot can send it (``max_ball_speed``); or a ball that speeds up in a cycle to more than
``IMPACT_GAIN`` x the speed of the robot point striking it (the fastest robot point within
``NEAR`` of the ball at the end of that cycle or the one before, which the world samples
each cycle), plus ``impact_slack``: energy no impact can give, found by learners in a
ball squeezed between links or pushed out of a deep penetration.  The env then pays no
reward for the episode and says why in ``info["invalid"]``; training and evaluation count
such episodes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kicklab.robot import MAX_SPEED, RobotSpec

#: a ball struck by a point moving at v leaves at most at (1 + e) v with an infinitely
#: heavy striker; SimSpark's ball bounce parameter is e = 0.8
IMPACT_GAIN = 1.8
#: m: robot points this close to the ball count as striking it
NEAR = 0.03
#: m/s: a ball that speeds up by less than this in a cycle was not struck (gravity adds 0.2)
STRUCK_GAIN = 0.5


@dataclass(frozen=True)
class GuardLimits:
    """What the guard accepts (a constructor argument of the world)."""

    #: SimSpark's own stops let a joint run one cycle's full-speed travel past them (7.0 deg:
    #: the toe at -7.02 deg against its -1 deg stop in the recorded M5a), plus 1 deg
    stop_overshoot_deg: float = math.degrees(MAX_SPEED * 0.02) + 1.0
    jump_deg: float = 30.0
    #: m/s; None = ``max_ball_speed`` of the robot
    ball_speed: float | None = None
    #: m/s allowed above ``IMPACT_GAIN`` x the striking speed: the strike is sampled at the
    #: ends of 20 ms cycles, a lower bound of its speed at the impact
    impact_slack: float = 0.5


def _box_corners(centre, size) -> np.ndarray:
    half = np.asarray(size[:3]) / 2.0
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return np.asarray(centre) + signs * half


def max_striking_speed(spec: RobotSpec) -> float:
    """An upper bound of how fast any point of a foot or toe can move relative to the torso:
    every leg joint of one leg at its speed limit, each turning the foot about its own axis
    at the zero-pose distance of the farthest foot corner (m/s)."""
    right = [b for b in spec.bodies if b.name in ("rfoot", "rtoe")]
    corners = np.concatenate([_box_corners(b.centre, b.size) for b in right])
    total = 0.0
    for joint in (j for j in spec.leg_joints if j.effector.startswith("r")):
        axis = np.asarray(joint.axis) / np.linalg.norm(joint.axis)
        arms = corners - np.asarray(joint.anchor)
        radius = np.linalg.norm(arms - np.outer(arms @ axis, axis), axis=1).max()
        total += joint.max_speed * radius
    return float(total)


def max_ball_speed(spec: RobotSpec) -> float:
    """The fastest a ball can leave a kick of this robot: ``IMPACT_GAIN`` x the striking
    bound (m/s)."""
    return IMPACT_GAIN * max_striking_speed(spec)


class PhysicsGuard:
    """Checks each cycle of a world; keeps the first reason it was not physical."""

    def __init__(self, spec: RobotSpec, limits: GuardLimits | None = None) -> None:
        limits = limits or GuardLimits()
        margin = math.radians(limits.stop_overshoot_deg)
        self.names = [j.perceptor for j in spec.joints]
        self.lower = np.array([j.lower for j in spec.joints]) - margin
        self.upper = np.array([j.upper for j in spec.joints]) + margin
        self.max_jump = math.radians(limits.jump_deg)
        self.max_ball_speed = limits.ball_speed or max_ball_speed(spec)
        self.impact_slack = limits.impact_slack
        self.reason: str | None = None  #: why the checked cycles were not physical
        self.cycles = 0  #: cycles checked since ``clear``
        self._last: np.ndarray | None = None
        self._ball_speed: float | None = None  #: the ball's speed at the last cycle
        self._strike = 0.0  #: the striking speed at the last cycle

    def clear(self) -> None:
        """Start a new stretch of checked cycles (a new kick)."""
        self.reason, self.cycles, self._last = None, 0, None
        self._ball_speed, self._strike = None, 0.0

    def check(self, angles: np.ndarray, ball_velocity, strike: float | None = None) -> None:
        """One cycle's joint angles (rad, spec order), ball velocity (m/s) and striking
        speed (m/s: the fastest robot point within ``NEAR`` of the ball; None: not sampled,
        the impact rule is off)."""
        self.cycles += 1
        speed = math.sqrt(sum(v * v for v in ball_velocity))
        if self.reason is None:
            self.reason = self._why(angles, speed) or self._impact(speed, strike)
        self._last, self._ball_speed = angles, speed
        self._strike = strike or 0.0

    def _impact(self, speed: float, strike: float | None) -> str | None:
        """Why the ball's gain this cycle is more than a strike can give, or None."""
        if strike is None or self._ball_speed is None or speed - self._ball_speed < STRUCK_GAIN:
            return None
        struck = max(strike, self._strike)
        if speed <= IMPACT_GAIN * struck + self.impact_slack:
            return None
        return (f"cycle {self.cycles}: ball sped up to {speed:.2f} m/s, struck at "
                f"{struck:.2f} m/s (at most {IMPACT_GAIN:g} x that)")

    def _why(self, angles: np.ndarray, speed: float) -> str | None:
        if not (np.all(np.isfinite(angles)) and math.isfinite(speed)):
            return f"cycle {self.cycles}: NaN in the state"
        past = np.flatnonzero((angles < self.lower) | (angles > self.upper))
        if past.size:
            j = past[0]
            return (f"cycle {self.cycles}: {self.names[j]} at {math.degrees(angles[j]):.1f} deg, "
                    "past its stop")
        if self._last is not None:
            jump = np.abs(angles - self._last)
            if jump.max() > self.max_jump:
                j = int(np.argmax(jump))
                return (f"cycle {self.cycles}: {self.names[j]} jumped "
                        f"{math.degrees(jump[j]):.1f} deg in one cycle")
        if speed > self.max_ball_speed:
            return (f"cycle {self.cycles}: ball at {speed:.1f} m/s, faster than a foot can "
                    f"send it ({self.max_ball_speed:.1f})")
        return None
