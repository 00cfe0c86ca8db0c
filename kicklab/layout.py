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
LIMIT_MARGIN = math.radians(0.5)  #: the action map stops this short of each limit
_ZERO3 = np.zeros(3)  #: c and f of a force perceptor that is not sent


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


#: the observation holds the desired kick distance times this (m -> tenths of 10 m)
DISTANCE_SCALE = 0.1


def task_columns(spec: RobotSpec) -> tuple[int, int]:
    """Observation indices of the desired direction and the (scaled) desired distance."""
    fields = obs_fields(spec)
    return fields["direction"].start, fields["distance"].start


def obs_size(spec: RobotSpec) -> int:
    """Length of the observation vector (120 for NAOToe, 92 for NAO)."""
    return sum(size for _, size in _sizes(spec))


class ObservationBuilder:
    """Builds Table I vectors from percepts; keeps the previous raw values for derivatives.

    The raw values (Table I's fields without counter, derivatives and the last
    five) are one vector; an index array computed once interleaves them, their
    derivatives and the rest into Table I's order.
    """

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec
        self.groups = {g: np.array([i for i, j in enumerate(spec.joints) if j.group == g])
                       for g in ("head", "arm", "leg")}
        self.sensors = [s.name for s in spec.force_sensors]
        self._order = ["lf", "rf", "lf1", "rf1"]
        self.sensors.sort(key=self._order.index)
        self.size = obs_size(spec)
        self._joints = np.concatenate([self.groups[g] for g in ("head", "arm", "leg")])
        #: per raw value: angles and ball 1, c * 10 and f * 0.05 per sensor, acc 0.1, gyro 0.01
        self._scale = np.concatenate([np.ones(len(self._joints) + 3),
                                      np.tile(np.repeat([10.0, 0.05], 3), len(self.sensors)),
                                      np.full(3, 0.1), np.full(3, 0.01)])
        n_raw = len(self._scale)
        self._order_idx = self._placement(n_raw)
        self._zero_deriv = np.zeros(n_raw)
        self._prev: np.ndarray | None = None

    def _placement(self, n_raw: int) -> np.ndarray:
        """Where each observation value sits in (raw, derivatives, counter + last five)."""
        order, k = [2 * n_raw], 0  # the counter first
        for size in self._raw_sizes():
            order += range(k, k + size)
            order += range(n_raw + k, n_raw + k + size)
            k += size
        return np.array(order + list(range(2 * n_raw + 1, 2 * n_raw + 6)))

    def reset(self) -> None:
        """Forget the previous percept (derivatives restart at 0)."""
        self._prev = None

    def _raw_values(self, p: Percept) -> np.ndarray:
        parts = [p.joint_angles[self._joints], p.ball_rel]
        for name in self.sensors:
            r = p.frp.get(name)
            parts += (_ZERO3, _ZERO3) if r is None else (r.c, r.f)
        parts += (p.acc, p.gyro)
        return np.concatenate(parts) * self._scale

    def build(self, p: Percept, counter: float, direction: float, distance: float,
              dt: float) -> np.ndarray:
        """The observation for percept ``p``; ``direction`` in rad, ``distance`` in m."""
        raw = self._raw_values(p)
        deriv = self._zero_deriv if self._prev is None else (raw - self._prev) / dt * DERIV_SCALE
        self._prev = raw
        up, ball = p.torso_up, p.ball_rel
        tail = np.array((counter, up[0], up[1], math.atan2(-ball[0], ball[1]), direction,
                         distance * DISTANCE_SCALE))
        return np.concatenate((raw, deriv, tail))[self._order_idx].astype(np.float32)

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
        self.lower = np.array([j.lower for j in joints]) + LIMIT_MARGIN
        self.upper = np.array([j.upper for j in joints]) - LIMIT_MARGIN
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
