"""Left-right mirroring (paper section IV-F): poses, observations, actions and kicks.

A kick learned for one leg kicks with the other in the mirror image of the world: mirror
the observation it is given, let it act, mirror its action.  Every map here is a signed
permutation derived from the robot spec's mirror table (``RobotSpec.mirror``: effector ->
(the other side's effector, sign)) and from the body frame (+x = the robot's right, the
one lateral axis):

* joints: left and right swap, angle and rate times the table's sign (pitch joints keep
  their sign; roll and yaw joints, whose left axis is the right one as in SimSpark, and
  the head's yaw, negate);
* vectors in the torso or a foot frame (ball position, force sensors' c and f,
  accelerometer, the up vector): x negates, and the left and right sensors swap;
* rates of turn (gyroscope, a pseudo-vector): x stays, y (roll) and z (yaw) negate;
* the ball's relative angle and the desired direction negate (+ = left); the counter
  and the desired distance stay.

Each map is its own inverse: mirroring twice gives back what was mirrored.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kicklab.errors import KicklabError
from kicklab.layout import ActionMap, ObservationBuilder, obs_fields
from kicklab.robot import RobotSpec, get_robot

LEGS = ("right", "left")
#: sign of each component of a vector under the mirror at the body frame's lateral axis x
VECTOR = (-1.0, 1.0, 1.0)
#: ... of a pseudo-vector (an angular rate): the reflection times its determinant, -1
PSEUDO = (1.0, -1.0, -1.0)


@dataclass(frozen=True)
class SignedPermutation:
    """``apply(v)[i] = sign[i] * v[index[i]]``: a mirror of a vector."""

    index: np.ndarray
    sign: np.ndarray

    def apply(self, v: np.ndarray) -> np.ndarray:
        """The mirror of ``v`` (same dtype)."""
        v = np.asarray(v)
        return (self.sign * v[..., self.index]).astype(v.dtype, copy=False)

    def is_involution(self) -> bool:
        """True when applying the map twice is the identity."""
        return bool(np.array_equal(self.index[self.index], np.arange(len(self.index)))
                    and np.all(self.sign * self.sign[self.index] == 1.0))


def check_leg(leg: str) -> str:
    """``leg`` if it is "right" or "left", else a KicklabError."""
    if leg not in LEGS:
        raise KicklabError(f"unknown leg {leg!r}; valid legs: {', '.join(LEGS)}")
    return leg


def other_leg(leg: str) -> str:
    """The other kicking leg."""
    return LEGS[1 - LEGS.index(check_leg(leg))]


def check_mirror_table(spec: RobotSpec) -> None:
    """A KicklabError unless every joint of ``spec`` has a mirror entry that maps back."""
    names = {j.effector for j in spec.joints}
    missing = sorted(names - set(spec.mirror))
    if missing:
        raise KicklabError(f"robot {spec.name!r} has no mirror table entry for "
                           f"{', '.join(missing)}: its kicks cannot be mirrored")
    for eff, (other, sign) in spec.mirror.items():
        if other not in names or spec.mirror[other] != (eff, sign):
            raise KicklabError(f"robot {spec.name!r}: mirror table entry {eff} -> "
                               f"{other} does not map back")


def _joint_map(spec: RobotSpec, effectors: list[str]) -> SignedPermutation:
    """The mirror of a vector with one value per effector (in this order)."""
    check_mirror_table(spec)
    index, sign = np.zeros(len(effectors), int), np.zeros(len(effectors))
    for k, eff in enumerate(effectors):
        other, s = spec.mirror[eff]
        index[effectors.index(other)], sign[effectors.index(other)] = k, s
    return SignedPermutation(index, sign)


def pose_mirror(spec: RobotSpec) -> SignedPermutation:
    """The mirror of a joint vector (angles or rates, spec order)."""
    return _joint_map(spec, [j.effector for j in spec.joints])


def mirror_pose(spec: RobotSpec, q: np.ndarray) -> np.ndarray:
    """The mirror image of joint angles ``q`` (rad, spec order; rows of a table too)."""
    return pose_mirror(spec).apply(np.asarray(q, dtype=float))


def _concat(parts: list[SignedPermutation]) -> SignedPermutation:
    """Maps of consecutive blocks as one map."""
    index, sign, start = [], [], 0
    for p in parts:
        index.append(p.index + start)
        sign.append(p.sign)
        start += len(p.index)
    return SignedPermutation(np.concatenate(index), np.concatenate(sign))


def _signs(values) -> SignedPermutation:
    """A block whose entries stay in place with these signs."""
    return SignedPermutation(np.arange(len(values)), np.asarray(values, dtype=float))


def _twice(block: SignedPermutation) -> SignedPermutation:
    """A block of values followed by their derivatives, both mirrored by ``block``."""
    return _concat([block, block])


def _force_block(spec: RobotSpec) -> SignedPermutation:
    """The force sensors' values (per sensor c and f) in the observation's sensor order."""
    sensors = ObservationBuilder(spec).sensors
    body = {s.name: s.body for s in spec.force_sensors}
    by_body = {b: n for n, b in body.items()}
    index, sign = np.zeros(6 * len(sensors), int), np.tile(VECTOR * 2, len(sensors))
    for k, name in enumerate(sensors):
        twin = by_body.get({"l": "r", "r": "l"}.get(body[name][0], "") + body[name][1:])
        if twin is None:
            raise KicklabError(f"robot {spec.name!r}: force sensor {name!r} has no mirror twin")
        m = sensors.index(twin)
        index[6 * m:6 * m + 6] = np.arange(6 * k, 6 * k + 6)
    return SignedPermutation(index, sign)


def _group(spec: RobotSpec, group: str) -> SignedPermutation:
    return _joint_map(spec, [j.effector for j in spec.joints if j.group == group])


def obs_mirror(spec: RobotSpec) -> SignedPermutation:
    """The mirror of a Table I observation of ``spec`` (see the module docstring)."""
    blocks = {
        "counter": lambda: _signs([1.0]),
        "head": lambda: _twice(_group(spec, "head")),
        "arms": lambda: _twice(_group(spec, "arm")),
        "legs": lambda: _twice(_group(spec, "leg")),
        "ball": lambda: _twice(_signs(VECTOR)),
        "force": lambda: _twice(_force_block(spec)),
        "acc": lambda: _twice(_signs(VECTOR)),
        "gyro": lambda: _twice(_signs(PSEUDO)),
        "up": lambda: _signs(VECTOR[:2]),
        "ball_angle": lambda: _signs([-1.0]),
        "direction": lambda: _signs([-1.0]),
        "distance": lambda: _signs([1.0]),
    }
    fields = obs_fields(spec)
    unknown = set(fields) - set(blocks)
    if unknown:
        raise KicklabError(f"observation fields {sorted(unknown)} have no mirror rule")
    parts = [blocks[name]() for name in fields]
    for name, part in zip(fields, parts):
        if len(part.index) != fields[name].size:
            raise KicklabError(f"mirror of field {name!r}: {len(part.index)} values, "
                               f"the field {fields[name].size}")
    return _concat(parts)


def action_mirror(spec: RobotSpec) -> SignedPermutation:
    """The mirror of a Table II action: per leg joint (angle, speed), the angle entry times
    the joint's sign, the speed entry as it is.  Exact for either action map, since the
    limits and the start pose of the two sides are each other's mirror image."""
    legs = _group(spec, "leg")
    index = np.stack([2 * legs.index, 2 * legs.index + 1], axis=1).reshape(-1)
    sign = np.stack([legs.sign, np.ones_like(legs.sign)], axis=1).reshape(-1)
    return SignedPermutation(index, sign)


def decoded_mirror(spec: RobotSpec, actions: ActionMap, action: np.ndarray) -> np.ndarray:
    """The mirror of ``action`` through the joint angles it asks for: decode, mirror the
    leg angles and speeds, encode (a check of ``action_mirror``)."""
    angles, speeds = actions.decode(action)
    legs = _group(spec, "leg")
    return actions.encode(legs.apply(angles), np.abs(legs.apply(speeds)))


# --- kicks ---------------------------------------------------------------------------------
def kick_leg(kick) -> str:
    """The leg a kick kicks with: its ``leg``, its file's metadata's, else "right"."""
    leg = getattr(kick, "leg", None) or getattr(kick, "meta", {}).get("leg") or "right"
    return check_leg(str(leg))


class MirroredKick:
    """``kick`` with the other leg: mirrored observation in, mirrored action out."""

    def __init__(self, kick, name: str | None = None, leg: str | None = None) -> None:
        spec = get_robot(kick.robot)
        self.inner, self.robot = kick, kick.robot
        self.name = name or f"{kick.name} (mirrored)"
        #: the kicking leg: the other one than ``kick``'s (a mirrored kick file names it)
        self.leg = check_leg(leg) if leg else other_leg(kick_leg(kick))
        self.meta = {**getattr(kick, "meta", {}), "leg": self.leg}
        self._obs, self._action = obs_mirror(spec), action_mirror(spec)

    def reset(self, actions: ActionMap) -> None:
        """Start a kick (the env's action map is its own mirror image)."""
        self.inner.reset(actions)

    def act(self, obs: np.ndarray, cycle: int) -> np.ndarray:
        """The mirror of the inner kick's action for the mirror of ``obs``."""
        action = np.asarray(self.inner.act(self._obs.apply(np.asarray(obs)), cycle))
        return self._action.apply(action)


def mirrored(kick, name: str | None = None):
    """The mirror of ``kick``: a ``MirroredKick``, or the original of a mirrored one."""
    if isinstance(kick, MirroredKick):
        return kick.inner
    return MirroredKick(kick, name)
