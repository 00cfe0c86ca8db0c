"""Observation (Table I) and action (Table II) layouts of the kick environment.

Observation, NAOToe (120 values; NAO: 92, legs 24 and force sensors 24):

====  =====  =============================================================
idx   count  field
====  =====  =============================================================
0     1      counter: learning cycles since the trigger / 18
1     4      head joints: 2 angles (rad), then their derivatives
5     16     arm joints: 8 angles (rad), then derivatives
21    28     leg joints (left leg lle1..7, right leg rle1..7): angles, then derivatives
49    6      ball position relative to the torso (m, torso frame), then derivatives
55    48     force sensors lf, rf, lf1, rf1: per sensor c (x, y, z) * 10 and
             f (x, y, z) * 0.05, all 24 values, then their 24 derivatives
103   6      accelerometer (m/s^2) * 0.1, then derivatives
109   6      gyroscope (deg/s) * 0.01, then derivatives
115   2      torso up vector x, y (world up in the torso frame)
117   1      ball relative angle (rad, + = to the robot's left)
118   1      desired kick direction (rad, + = left)
119   1      desired kick distance (m) / 10
====  =====  =============================================================

Derivatives are the per-second rate of the scaled value times 0.1.  Frames are
SimSpark's body frame (+x right, +y forward, +z up).

Action (28 for NAOToe, 24 for NAO): per leg joint, left leg then right leg in
spec order, a pair (angle, speed) in [-1, 1].  The angle maps onto the
joint's range (``centered``: 0 = start pose, +-1 = the limits; ``linear``: the
paper's -1 = min, +1 = max); the speed maps linearly onto [0, 6.1395] rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kicklab.robot import RobotSpec
from kicklab.sensors import Percept

LAYOUT_VERSION = 1
DERIV_SCALE = 0.1
ACTION_MAPS = ("centered", "linear")
_LIMIT_MARGIN = math.radians(0.5)


@dataclass(frozen=True)
class Field:
    """A named slice of the observation vector."""

    name: str
    start: int
    size: int

    @property
    def slice(self) -> slice:
        """The slice of this field in the observation vector."""
        return slice(self.start, self.start + self.size)


def _sizes(spec: RobotSpec) -> list[tuple[str, int]]:
    n = {g: sum(1 for j in spec.joints if j.group == g) for g in ("head", "arm", "leg")}
    return [("counter", 1), ("head", 2 * n["head"]), ("arms", 2 * n["arm"]),
            ("legs", 2 * n["leg"]), ("ball", 6), ("force", 12 * len(spec.force_sensors)),
            ("acc", 6), ("gyro", 6), ("up", 2), ("ball_angle", 1), ("direction", 1),
            ("distance", 1)]


def obs_fields(spec: RobotSpec) -> dict[str, Field]:
    """Observation fields of a robot, in order, with their slices."""
    out, start = {}, 0
    for name, size in _sizes(spec):
        out[name] = Field(name, start, size)
        start += size
    return out


def obs_size(spec: RobotSpec) -> int:
    """Length of the observation vector (120 for NAOToe, 92 for NAO)."""
    return sum(size for _, size in _sizes(spec))


class ObservationBuilder:
    """Builds Table I vectors from percepts; keeps the previous raw values for derivatives."""

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec
        self.groups = {g: np.array([i for i, j in enumerate(spec.joints) if j.group == g])
                       for g in ("head", "arm", "leg")}
        self.sensors = [s.name for s in spec.force_sensors]
        self._order = ["lf", "rf", "lf1", "rf1"]
        self.sensors.sort(key=self._order.index)
        self.size = obs_size(spec)
        self._prev: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the previous percept (derivatives restart at 0)."""
        self._prev = None

    def _raw(self, p: Percept) -> np.ndarray:
        force = []
        for name in self.sensors:
            r = p.frp.get(name)
            force += [0.0] * 6 if r is None else [*(r.c * 10.0), *(r.f * 0.05)]
        return np.concatenate([p.joint_angles[self.groups["head"]],
                               p.joint_angles[self.groups["arm"]],
                               p.joint_angles[self.groups["leg"]], p.ball_rel,
                               np.array(force), p.acc * 0.1, p.gyro * 0.01])

    def build(self, p: Percept, counter: float, direction: float, distance: float,
              dt: float) -> np.ndarray:
        """The observation for percept ``p``; ``direction`` in rad, ``distance`` in m."""
        raw = self._raw(p)
        deriv = np.zeros_like(raw) if self._prev is None else (raw - self._prev) / dt * DERIV_SCALE
        self._prev = raw
        parts, k = [np.array([counter])], 0
        for size in self._raw_sizes():
            parts += [raw[k:k + size], deriv[k:k + size]]
            k += size
        angle = math.atan2(-p.ball_rel[0], p.ball_rel[1])
        parts.append(np.array([p.torso_up[0], p.torso_up[1], angle, direction, distance / 10]))
        return np.concatenate(parts).astype(np.float32)

    def _raw_sizes(self) -> list[int]:
        return [len(self.groups["head"]), len(self.groups["arm"]), len(self.groups["leg"]), 3,
                6 * len(self.sensors), 3, 3]


class ActionMap:
    """Maps a [-1, 1] action to target angles and max speeds of the leg joints."""

    def __init__(self, spec: RobotSpec, start_pose: np.ndarray, mode: str = "centered") -> None:
        if mode not in ACTION_MAPS:
            from kicklab.errors import KicklabError

            raise KicklabError(f"unknown action map {mode!r}; valid: {', '.join(ACTION_MAPS)}")
        self.mode = mode
        self.index = np.array([i for i, j in enumerate(spec.joints) if j.group == "leg"])
        joints = [spec.joints[i] for i in self.index]
        self.lower = np.array([j.lower for j in joints]) + _LIMIT_MARGIN
        self.upper = np.array([j.upper for j in joints]) - _LIMIT_MARGIN
        self.max_speed = np.array([j.max_speed for j in joints])
        self.start = np.clip(start_pose[self.index], self.lower, self.upper)
        self.size = 2 * len(self.index)

    def angles(self, a: np.ndarray) -> np.ndarray:
        """Target angles (rad) of the leg joints for the angle halves of an action."""
        a = np.clip(a, -1.0, 1.0)
        if self.mode == "linear":
            return self.lower + (a + 1.0) / 2.0 * (self.upper - self.lower)
        return np.where(a >= 0, self.start + a * (self.upper - self.start),
                        self.start + a * (self.start - self.lower))

    def decode(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(target angles rad, max speeds rad/s) of the leg joints for an action."""
        action = np.asarray(action, dtype=float).reshape(-1, 2)
        speed = (np.clip(action[:, 1], -1.0, 1.0) + 1.0) / 2.0 * self.max_speed
        return self.angles(action[:, 0]), speed

    def encode(self, angles: np.ndarray, speeds: np.ndarray) -> np.ndarray:
        """The action that decodes to these angles (rad) and speeds (rad/s)."""
        angles = np.clip(angles, self.lower, self.upper)
        if self.mode == "linear":
            a = 2.0 * (angles - self.lower) / (self.upper - self.lower) - 1.0
        else:
            up = np.maximum(self.upper - self.start, 1e-9)
            down = np.maximum(self.start - self.lower, 1e-9)
            a = np.where(angles >= self.start, (angles - self.start) / up,
                         (angles - self.start) / down)
        s = 2.0 * np.clip(speeds / self.max_speed, 0.0, 1.0) - 1.0
        return np.stack([a, s], axis=1).reshape(-1).astype(np.float32)
