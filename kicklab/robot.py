"""Data-only specs of the SimSpark NAO (type 0) and NAOToe (type 4).

Every number comes from ``shared/specs/simspark-nao.md`` (SimSpark's rsg
files).  Coordinates are SimSpark's body frame in the zero pose: +x = the
robot's right, +y = forward, +z = up, origin = torso centre.  Right-side
values are given; the left side's bodies and anchors are their mirror image (x
negated).  Left joint axes: a pitch, toe or hip yaw-pitch axis (one with an
x-component) is reflected like a pseudo-vector, as in SimSpark (a pure x axis
stays; hip yaw-pitch's (-0.7071, 0, 0.7071) becomes (-0.7071, 0, -0.7071)).  The
roll and yaw joints (hip roll, ankle roll, shoulder roll, elbow yaw, elbow roll;
``LEFT_AXIS_AS_RIGHT``) keep the right side's axis, as in SimSpark, so the same
command on both hip rolls moves both feet to the same side; their limits are
mirrored (hip roll: right -45..25, left -25..45; shoulder roll: right -95..1,
left -1..95).  ``RobotSpec.mirror`` gives, per joint, the sign that mirrors a
pose with these axes.

This module holds data only; the URDF (``kicklab.urdf``) and every runtime
lookup are derived from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

Vec3 = tuple[float, float, float]

#: Joint speed limit of every hinge (351.77 deg/s), rad/s.
MAX_SPEED = math.pi * 351.77 / 180.0
#: Motor torque limit of every hinge, N*m.
MAX_TORQUE = 10.0
#: Length of the NAOToe toe box along y, m (naorobottypes.rb ToeLength).
TOE_LENGTH = 0.035517656
#: Version of the joint conventions: 3 = every roll and yaw joint of both sides shares an
#: axis, as in SimSpark; 2 = kicklab before 2026-12-23, which reflected the left shoulder
#: roll, elbow yaw and elbow roll axes; 1 = before 2026-12-20, which also reflected the left
#: hip and ankle roll axes (kick files made then say so and are carried over:
#: ``kicklab.kicks.carried``).
WORLD_VERSION = 3
#: left joints (NAO names without the side) whose axis is the right side's (SimSpark's rsg):
#: the legs' since world 2, the arms' since world 3
LEFT_AXIS_AS_RIGHT = ("HipRoll", "AnkleRoll", "ShoulderRoll", "ElbowYaw", "ElbowRoll")


@dataclass(frozen=True)
class Body:
    """One rigid body: primitive shape, mass and centre in the torso frame."""

    name: str
    shape: str  # "box" | "sphere" | "capsule"
    size: tuple[float, ...]  # box (x, y, z); sphere (r,); capsule (r, length)
    mass: float
    centre: Vec3
    collides: bool = True


@dataclass(frozen=True)
class Joint:
    """One hinge: SimSpark effector/perceptor names, NAO name, axis, anchor, limits."""

    effector: str
    perceptor: str
    nao_name: str
    parent: str
    child: str
    axis: Vec3
    anchor: Vec3  # in the torso frame, zero pose
    lower_deg: float
    upper_deg: float
    max_speed: float = MAX_SPEED
    group: str = "leg"  # "head" | "arm" | "leg"

    @property
    def lower(self) -> float:
        """Lower limit in radians."""
        return math.radians(self.lower_deg)

    @property
    def upper(self) -> float:
        """Upper limit in radians."""
        return math.radians(self.upper_deg)


@dataclass(frozen=True)
class ForceSensor:
    """A force resistance perceptor attached to a body (foot or toe)."""

    name: str
    body: str


@dataclass(frozen=True)
class RobotSpec:
    """A whole robot: bodies, joints in SimSpark order, sensors, mirror table."""

    name: str
    type_id: int
    bodies: tuple[Body, ...]
    joints: tuple[Joint, ...]
    force_sensors: tuple[ForceSensor, ...]
    #: effector -> (mirrored effector, sign): the mirrored angle is sign * angle.
    mirror: dict[str, tuple[str, int]] = field(default_factory=dict)
    torso: str = "torso"
    urdf_file: str = ""

    @property
    def total_mass(self) -> float:
        """Sum of all body masses, kg."""
        return sum(b.mass for b in self.bodies)

    def joint(self, effector: str) -> Joint:
        """The joint with this effector name."""
        for j in self.joints:
            if j.effector == effector:
                return j
        raise KeyError(effector)

    def body(self, name: str) -> Body:
        """The body with this name."""
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(name)

    @property
    def leg_joints(self) -> tuple[Joint, ...]:
        """Leg joints, left leg then right leg (the action order of Table II)."""
        return tuple(j for j in self.joints if j.group == "leg")


def _side(v: Vec3, sign: int) -> Vec3:
    return (sign * v[0], v[1], v[2])


def _reflect(axis: Vec3) -> Vec3:
    """An axis reflected in x as a pseudo-vector."""
    return (axis[0], -axis[1], -axis[2])


def _left_axis(axis: Vec3, nao_name: str) -> Vec3:
    """The left joint's axis: the right one for ``LEFT_AXIS_AS_RIGHT``, else reflected."""
    return axis if nao_name in LEFT_AXIS_AS_RIGHT else _reflect(axis)


def _mirror_sign(axis: Vec3) -> int:
    """+1 if the axis reflected is the axis itself (pitch), else -1 (roll, yaw): the sign of
    the limits' mirror between sides."""
    return 1 if abs(axis[0]) > 1e-9 else -1


# Right-side part tables: name, shape, size, mass, centre, collides.
_ARM_BODIES = (
    ("shoulder", "sphere", (0.01,), 0.070, (0.098, 0.0, 0.075), False),
    ("upperarm", "box", (0.07, 0.08, 0.06), 0.150, (0.108, 0.02, 0.075), True),
    ("elbow", "sphere", (0.01,), 0.035, (0.098, 0.09, 0.084), False),
    ("lowerarm", "box", (0.05, 0.11, 0.05), 0.200, (0.098, 0.14, 0.084), True),
)
_LEG_BODIES = (
    ("hip1", "sphere", (0.01,), 0.090, (0.055, -0.01, -0.115), False),
    ("hip2", "sphere", (0.01,), 0.125, (0.055, -0.01, -0.115), False),
    ("thigh", "box", (0.07, 0.07, 0.14), 0.275, (0.055, 0.0, -0.155), True),
    ("shank", "box", (0.08, 0.07, 0.11), 0.225, (0.055, 0.005, -0.28), True),
    ("ankle", "sphere", (0.01,), 0.125, (0.055, -0.005, -0.335), False),
)
_FOOT_T0 = ("foot", "box", (0.08, 0.16, 0.02), 0.200, (0.055, 0.025, -0.375), True)
_FOOT_T4 = (
    ("foot", "box", (0.08, 0.16 - TOE_LENGTH, 0.02), 0.177801465,
     (0.055, 0.007241172, -0.375), True),
    ("toe", "box", (0.08, TOE_LENGTH, 0.01), 0.022198535,
     (0.055, 0.087241172, -0.38), True),
)

# Right-side joints: suffix, NAO name, parent, child, axis, anchor, (lo, hi) right, group.
_HIP1_AXIS_R = (-math.sqrt(0.5), 0.0, math.sqrt(0.5))
_ARM_JOINTS = (
    ("1", "ShoulderPitch", "torso", "shoulder", (1, 0, 0), (0.098, 0, 0.075), (-120, 120)),
    ("2", "ShoulderRoll", "shoulder", "upperarm", (0, 0, 1), (0.098, 0, 0.075), (-95, 1)),
    ("3", "ElbowYaw", "upperarm", "elbow", (0, 1, 0), (0.098, 0.09, 0.084), (-120, 120)),
    ("4", "ElbowRoll", "elbow", "lowerarm", (0, 0, 1), (0.098, 0.09, 0.084), (-1, 90)),
)
_LEG_JOINTS = (
    ("1", "HipYawPitch", "torso", "hip1", _HIP1_AXIS_R, (0.055, -0.01, -0.115), (-90, 1)),
    ("2", "HipRoll", "hip1", "hip2", (0, 1, 0), (0.055, -0.01, -0.115), (-45, 25)),
    ("3", "HipPitch", "hip2", "thigh", (1, 0, 0), (0.055, -0.01, -0.115), (-25, 100)),
    ("4", "KneePitch", "thigh", "shank", (1, 0, 0), (0.055, -0.005, -0.235), (-130, 1)),
    ("5", "AnklePitch", "shank", "ankle", (1, 0, 0), (0.055, -0.005, -0.335), (-45, 75)),
    ("6", "AnkleRoll", "ankle", "foot", (0, 1, 0), (0.055, -0.005, -0.34), (-25, 45)),
)
_TOE_JOINT = ("7", "ToePitch", "foot", "toe", (1, 0, 0), (0.055, 0.069482344, -0.385), (-1, 70))


def _bodies(rows, prefix: str, sign: int) -> list[Body]:
    return [Body(prefix + n, s, size, m, _side(c, sign), col) for n, s, size, m, c, col in rows]


def _joints(rows, kind: str, group: str, side: str, sign: int) -> list[Joint]:
    out = []
    for suffix, nao, parent, child, axis, anchor, (lo, hi) in rows:
        axis = tuple(float(a) for a in axis)
        if sign < 0:
            flip = _mirror_sign(axis)
            axis = _left_axis(axis, nao)
            lo, hi = (lo, hi) if flip > 0 else (-hi, -lo)
        par = parent if parent == "torso" else side + parent
        out.append(Joint(
            effector=f"{side}{kind}e{suffix}", perceptor=f"{side}{kind}j{suffix}",
            nao_name=("R" if side == "r" else "L") + nao, parent=par, child=side + child,
            axis=axis, anchor=_side(anchor, sign), lower_deg=lo, upper_deg=hi, group=group))
    return out


def _head() -> tuple[list[Body], list[Joint]]:
    bodies = [
        Body("torso", "box", (0.10, 0.10, 0.18), 1.2171, (0.0, 0.0, 0.0)),
        Body("neck", "capsule", (0.015, 0.08), 0.050, (0.0, 0.0, 0.09)),
        Body("head", "sphere", (0.065,), 0.350, (0.0, 0.0, 0.155)),
    ]
    joints = [
        Joint("he1", "hj1", "HeadYaw", "torso", "neck", (0.0, 0.0, 1.0), (0.0, 0.0, 0.09),
              -120, 120, group="head"),
        Joint("he2", "hj2", "HeadPitch", "neck", "head", (1.0, 0.0, 0.0), (0.0, 0.0, 0.15),
              -45, 45, group="head"),
    ]
    return bodies, joints


def _mirror_table(joints: list[Joint]) -> dict[str, tuple[str, int]]:
    """Per effector: the other side's effector and the sign that mirrors an angle: +1 where
    the two axes are each other's reflection, -1 where they are the same vector (and for
    the head's yaw, which maps onto itself)."""
    by_name = {j.effector: j for j in joints}
    table = {}
    for j in joints:
        other = j.effector
        if j.effector[0] in "lr" and j.group != "head":
            other = ("r" if j.effector[0] == "l" else "l") + j.effector[1:]
        reflected = np.allclose(_reflect(j.axis), by_name[other].axis)
        table[j.effector] = (other, 1 if reflected else -1)
    return table


def build_spec(toes: bool) -> RobotSpec:
    """Assemble the NAO (toes=False, type 0) or NAOToe (toes=True, type 4) spec."""
    bodies, joints = _head()
    leg_rows = _LEG_JOINTS + ((_TOE_JOINT,) if toes else ())
    foot_rows = _FOOT_T4 if toes else (_FOOT_T0,)
    for side, sign in (("l", -1), ("r", 1)):
        bodies += _bodies(_ARM_BODIES, side, sign)
        joints += _joints(_ARM_JOINTS, "a", "arm", side, sign)
    for side, sign in (("l", -1), ("r", 1)):
        bodies += _bodies(_LEG_BODIES + foot_rows, side, sign)
        joints += _joints(leg_rows, "l", "leg", side, sign)
    sensors = [ForceSensor("lf", "lfoot"), ForceSensor("rf", "rfoot")]
    if toes:
        sensors += [ForceSensor("lf1", "ltoe"), ForceSensor("rf1", "rtoe")]
    name = "naotoe" if toes else "nao"
    return RobotSpec(name=name, type_id=4 if toes else 0, bodies=tuple(bodies),
                     joints=tuple(joints), force_sensors=tuple(sensors),
                     mirror=_mirror_table(joints), urdf_file=f"{name}.urdf")


NAO = build_spec(toes=False)
NAOTOE = build_spec(toes=True)
ROBOTS: dict[str, RobotSpec] = {"naotoe": NAOTOE, "nao": NAO}


def get_robot(name: str) -> RobotSpec:
    """The spec for a robot name; unknown names raise a ``KicklabError`` listing valid ones."""
    from kicklab.errors import KicklabError

    try:
        return ROBOTS[name]
    except KeyError:
        raise KicklabError(
            f"unknown robot {name!r}; valid robots: {', '.join(ROBOTS)}") from None
