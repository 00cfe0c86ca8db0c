"""Scripted motions around the kick: a crouched stand and stepping in place.

Both are open-loop joint-angle trajectories built once from a small sagittal
leg IK (thigh (0, 0.005, -0.12), shank (0, 0, -0.10), from the spec's anchors)
and played by the agent-side angle controller.  Lateral weight shift uses the
hip and ankle rolls; a foot is lifted by shortening its leg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kicklab.robot import RobotSpec

THIGH = (0.005, -0.12)  #: hip pitch to knee, (y, z) in the torso frame, m
SHANK = (0.0, -0.10)  #: knee to ankle pitch, m


@dataclass(frozen=True)
class GaitParams:
    """Parameters of the stand pose and the step-in-place motion."""

    leg_height: float = 0.195  #: hip-pitch to ankle-pitch vertical distance when standing, m
    foot_forward: float = 0.005  #: ankle ahead of the hip pitch axis, m
    torso_pitch_deg: float = 0.0  #: forward lean of the torso (added to the hip pitches)
    period_cycles: int = 24  #: one full left-right stepping period, cycles
    sway_deg: float = 6.0  #: hip-roll amplitude of the lateral weight shift
    lift: float = 0.015  #: how much the swing foot is lifted, m
    lift_phase: float = 0.0  #: lift lags the sway by this fraction of a period
    arm_pitch_deg: float = -90.0  #: shoulder pitch of both arms (arms hang down)
    #: arms pressed into their shoulder-roll stops, 1 deg in (negative = in): where every
    #: bundled kick was made (until world 3 the stops held both arms there, whatever was
    #: asked).  Held 1 deg out by the motors instead, keyframe-reach fell 65 in 100, not 15
    arm_roll_deg: float = -1.0


#: per-robot gait changes: NAO (flat feet, no toes) fell in 2 of 100 seeded 30 s step-in-place
#: runs with a 15 mm lift and in none with 12 mm (benchmarks/motions.py)
ROBOT_GAIT = {"nao": {"lift": 0.012}}


def gait_params(spec: RobotSpec) -> GaitParams:
    """The default gait parameters of a robot."""
    return GaitParams(**ROBOT_GAIT.get(spec.name, {}))


def leg_ik(y: float, z: float, foot_pitch: float = 0.0) -> tuple[float, float, float]:
    """Hip pitch, knee, ankle pitch (rad, SimSpark signs) putting the ankle at (y, z) from the hip.

    Positive hip pitch moves the leg forward, the knee flexes negative, positive
    ankle pitch lifts the toes; ``foot_pitch`` is the foot's pitch relative to the torso.
    """
    l1, d1 = math.hypot(*THIGH), math.atan2(THIGH[0], -THIGH[1])
    l2 = math.hypot(*SHANK)
    d = min(math.hypot(y, z), l1 + l2 - 1e-6)
    gamma = math.atan2(y, -z)
    phi1 = gamma + math.acos((l1 * l1 + d * d - l2 * l2) / (2 * l1 * d))
    phi2 = gamma - math.acos((l2 * l2 + d * d - l1 * l1) / (2 * l2 * d))
    hip = phi1 - d1
    knee = phi2 - hip
    return hip, knee, foot_pitch - phi2


class PoseBuilder:
    """Turns leg targets into a full joint-angle vector in the spec's order."""

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec
        self.index = {j.effector: i for i, j in enumerate(spec.joints)}
        self.lower = np.array([j.lower for j in spec.joints])
        self.upper = np.array([j.upper for j in spec.joints])

    def pose(self, params: GaitParams, left: tuple[float, float, float],
             right: tuple[float, float, float], shift: float) -> np.ndarray:
        """Joint angles for legs at (forward, height, lift) each and a lateral shift (rad).

        ``shift`` > 0 moves both feet to the robot's right (the torso over the left foot).
        """
        q = np.zeros(len(self.spec.joints))
        lean = math.radians(params.torso_pitch_deg)
        for side, (fwd, height, lift), mirror in (("l", left, 1.0), ("r", right, -1.0)):
            hip, knee, ankle = leg_ik(fwd, -(height - lift))
            self._set(q, f"{side}le3", hip + lean)
            self._set(q, f"{side}le4", knee)
            self._set(q, f"{side}le5", ankle)
            # both roll joints share an axis: the same angles tilt both legs alike (a shift)
            self._set(q, f"{side}le2", -shift)
            self._set(q, f"{side}le6", shift)
            self._set(q, f"{side}ae1", math.radians(params.arm_pitch_deg))
            # both shoulder rolls share an axis (+ = to the robot's left): out is + on the left
            # (the range clips "in" at the stops: left -1..95, right -95..1)
            self._set(q, f"{side}ae2", mirror * math.radians(params.arm_roll_deg))
        return np.clip(q, self.lower, self.upper)

    def _set(self, q: np.ndarray, effector: str, value: float) -> None:
        i = self.index.get(effector)
        if i is not None:
            q[i] = value


def stand_pose(spec: RobotSpec, params: GaitParams | None = None) -> np.ndarray:
    """The crouched standing pose (rad, spec order) the scenario starts from."""
    p = params or gait_params(spec)
    leg = (p.foot_forward, p.leg_height, 0.0)
    return PoseBuilder(spec).pose(p, leg, leg, 0.0)


def step_in_place_table(spec: RobotSpec, params: GaitParams | None = None) -> np.ndarray:
    """One period of stepping in place: (period_cycles, n_joints) target angles.

    The torso sways sinusoidally; each foot lifts (half-sine) while the weight
    is on the other foot.  The table starts at the stand pose (phase 0).
    """
    p = params or gait_params(spec)
    builder = PoseBuilder(spec)
    rows = []
    for k in range(p.period_cycles):
        phase = 2 * math.pi * k / p.period_cycles
        shift = math.radians(p.sway_deg) * math.sin(phase)
        lift_wave = math.sin(phase - 2 * math.pi * p.lift_phase)
        lift_right = p.lift * max(0.0, lift_wave)  # weight on the left: right foot up
        lift_left = p.lift * max(0.0, -lift_wave)
        rows.append(builder.pose(p, (p.foot_forward, p.leg_height, lift_left),
                                 (p.foot_forward, p.leg_height, lift_right), shift))
    return np.array(rows)
