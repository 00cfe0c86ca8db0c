"""The game model's parameters: one dataclass, a docstring per field, each with its source.

Measured in kicklab's physics world (per kick, from its records): the kick outcomes, falls
and kickable area.  Taken from kicklab's task: the kick's cycles.  Taken from SimSpark
(``shared/specs``): the field, goals, ball roll-out and the free-kick distance.  Modelled
(chosen, typical of RoboCup 3D teams): walking, turning, line-up, get-up, strategy,
interception and the goalkeeper.  Calibrated (``benchmarks/duel_calibrate.py``, against the
paper's goal rate): the contest rule's strength, the goalkeeper's reach and the shot margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from kicklab.rewards import STABLE_CYCLES

#: SimSpark cycle, s (``kicklab.world.CYCLE``)
CYCLE_S = 0.02
#: learning cycles of a kick (``kicklab.scenario.KICK_CYCLES``): the ball leaves the foot
KICK_CYCLES = 18
#: the training rectangle's area, cm^2 (``ScenarioParams`` start_x x start_y: 13 x 10 cm)
TRAINING_AREA_CM2 = 130.0


@dataclass(frozen=True)
class GameParams:
    """A game: team size, length, and the kinematic players' abilities."""

    players: int = 11  #: players per team (SimSpark: 11)
    minutes: float = 10.0  #: game length, two halves (SimSpark: 2 x 5 min)
    field_x: float = 15.0  #: half field length, m (SimSpark FieldLength 30)
    field_y: float = 10.0  #: half field width, m (SimSpark FieldWidth 20)
    goal_half: float = 1.05  #: half goal width, m (SimSpark GoalWidth 2.1)
    ball_radius: float = 0.042  #: m (SimSpark BallRadius); a goal = whole ball past the line
    penalty_x: float = 1.8  #: penalty area depth, m (SimSpark PenaltyLength)
    penalty_y: float = 3.0  #: penalty area half width, m (SimSpark: lines at y = +-3)
    roll_tau: float = 0.9415  #: ball speed decay time constant, s (SimSpark measured)
    walk_speed: float = 0.6  #: walking speed, m/s (modelled: NAO omni walks 0.5-0.7 m/s)
    turn_speed_deg: float = 90.0  #: turning around the ball to aim, deg/s (modelled)
    approach_turn: float = 0.5  #: share of ``turn_speed_deg`` a player turns at while it
    #: walks to the ball (curving onto the kick's line; the rest of the turn at the ball)
    #: (modelled)
    react_s: float = 0.4  #: reaction before a player starts for a new ball point, s (modelled)
    align_ref_s: float = 1.0  #: fine line-up time into a kickable area of the training
    #: rectangle's size, s; it scales as sqrt(130 cm^2 / area) (modelled)
    align_min_s: float = 0.5  #: shortest fine line-up, s (modelled)
    align_max_s: float = 8.0  #: longest fine line-up, s (modelled)
    kick_busy_s: float = STABLE_CYCLES * CYCLE_S  #: the kicker is busy from the kick's
    #: trigger to the end of its stabilisation, s (kicklab's task: 88 cycles = 1.76 s)
    contact_s: float = KICK_CYCLES * CYCLE_S  #: trigger to ball leaving the foot, s (18 cycles)
    getup_s: float = 3.0  #: lying and getting up after a fall, s (modelled)
    body_radius: float = 0.2  #: a field player blocks a rolling ball this close, m (modelled)
    block_speed: float = 1.0  #: ... if the ball is this slow, m/s (modelled)
    keeper_reach: float = 0.4  #: a goalkeeper stops a ball passing this close (a dive; it does
    #: not walk to a kicked ball), m (calibrated: ``benchmarks/duel_calibrate.py``)
    scramble_m: float = 1.0  #: the winner of a duel for the ball pushes it this far, m
    #: (modelled)
    duel_lead_s: float = 1.0  #: the first at a contested ball wins its duel with chance
    #: 1/2 + head start / (2 x this): for sure with this head start, s (calibrated:
    #: ``benchmarks/duel_calibrate.py``)
    scramble_s: float = 1.5  #: a duel lasts this long; its loser is held up twice as long,
    #: s (modelled)
    dribble_m: float = 3.0  #: a player with no shot or pass dribbles up to this far, m
    #: (modelled)
    dribble_speed: float = 0.4  #: walking with the ball, m/s (modelled)
    goal_pause_s: float = 3.0  #: from a goal to its kick-off, s (modelled)
    shot_margin: float = 2.0  #: shoot when the goal is within the kick's median distance
    #: plus this, m (strategy; calibrated: ``benchmarks/duel_calibrate.py``)

    def __post_init__(self) -> None:
        from kicklab.errors import KicklabError

        if not 1 <= self.players <= 11:
            raise KicklabError(f"players must be 1..11 per team, got {self.players}")
        if not (math.isfinite(self.minutes) and self.minutes > 0):
            raise KicklabError(f"minutes must be > 0, got {self.minutes:g}")

    @property
    def seconds(self) -> float:
        """Game length, s."""
        return self.minutes * 60.0

    def align_s(self, area_cm2: float) -> float:
        """Fine line-up time of a kick whose kickable area is ``area_cm2``, s."""
        if area_cm2 <= 0:
            return self.align_max_s
        t = self.align_ref_s * math.sqrt(TRAINING_AREA_CM2 / area_cm2)
        return min(self.align_max_s, max(self.align_min_s, t))
