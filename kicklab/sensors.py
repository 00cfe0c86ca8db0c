"""SimSpark's perceptors read from a PyBullet world.

Frames: every body-frame vector is in SimSpark's body frame (+x right,
+y forward, +z up).  Units: joint angles rad here (degrees in the SimSpark
message view, ``kicklab.agent``), gyro deg/s, accelerometer m/s^2 (+9.81 up at
rest), force resistance perceptors: contact point in m in the foot's (toe's)
own frame and force in N on that body, in that frame.

Contact forces are read after the last physics substep of the cycle; PyBullet
reports them as force (impulse / substep), so they are correct with substeps.

Cost: ``read`` runs every cycle, so it reads each body's state once, through
client functions bound once, and does its 3-vector algebra on Python floats
(numpy's per-call overhead is larger than the work for 3 values).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from kicklab.world import World

_CYCLE = 0.02  #: world.CYCLE (not imported: world imports this module)
_GRAVITY = 9.81  #: world.GRAVITY

Vec3 = tuple[float, float, float]


@dataclass(slots=True)
class ForceReading:
    """One force resistance perceptor: contact point c (m) and force f (N), body frame."""

    c: np.ndarray
    f: np.ndarray


@dataclass(slots=True)
class Percept:
    """Everything the agent perceives at the end of one cycle."""

    joint_angles: np.ndarray  #: rad, spec order
    gyro: np.ndarray  #: deg/s, torso frame
    acc: np.ndarray  #: m/s^2, torso frame
    torso_up: np.ndarray  #: the world up vector in the torso frame (0, 0, 1 when upright)
    ball_rel: np.ndarray  #: ball centre minus torso centre, torso frame, m
    frp: dict[str, ForceReading] = field(default_factory=dict)  #: only bodies in contact

    def force(self, name: str) -> float:
        """Magnitude of the vertical force at one perceptor, N (0 when it is not sent)."""
        r = self.frp.get(name)
        return 0.0 if r is None else float(r.f[2])


def _to_body(m, x: float, y: float, z: float) -> Vec3:
    """``R.T @ (x, y, z)`` for the row-major rotation ``m`` (world from body)."""
    return (m[0] * x + m[3] * y + m[6] * z, m[1] * x + m[4] * y + m[7] * z,
            m[2] * x + m[5] * y + m[8] * z)


class SensorReader:
    """Builds a ``Percept`` from the world's state after a cycle."""

    def __init__(self, world: World) -> None:
        self.world = world
        spec, c = world.spec, world.client
        self.sensor_links = {s.name: world.link_index[s.body] for s in spec.force_sensors}
        self._link_sensor = {v: k for k, v in self.sensor_links.items()}
        self.last_angles: np.ndarray | None = None
        #: joint rates (rad/s) at the last percept, spec order (the stops' bounce reads them)
        self.last_rates: np.ndarray | None = None
        #: (velocity, rotation) of the torso at the last cycles, oldest first, at most 3
        self._history: list[tuple[Vec3, tuple]] = []
        # client functions bound once (BulletClient resolves each attribute per call)
        self._joint_states = c.getJointStates
        self._pose = c.getBasePositionAndOrientation
        self._velocity = c.getBaseVelocity
        self._matrix = c.getMatrixFromQuaternion
        self._contacts = c.getContactPoints
        self._link_states = c.getLinkStates

    def reset(self) -> None:
        """Forget velocity history (after a beam or a state restore)."""
        self.last_angles = None
        self.last_rates = None
        self._history.clear()

    def snapshot(self) -> tuple:
        """The reader's history (last angles, torso velocities), for ``restore``."""
        return self.last_angles, self.last_rates, list(self._history)

    def restore(self, snap: tuple) -> None:
        """Return to a history taken by ``snapshot``."""
        self.last_angles, self.last_rates, history = snap
        self._history = list(history)

    def read(self) -> Percept:
        """The percept of the current state."""
        w = self.world
        states = self._joint_states(w.robot, w.joint_ids)
        angles = np.array([s[0] for s in states])
        self.last_angles = angles
        self.last_rates = np.array([s[1] for s in states])
        (px, py, pz), quat = self._pose(w.robot)
        m = self._matrix(quat)
        v, (ox, oy, oz) = self._velocity(w.robot)
        bx, by, bz = self._pose(w.ball)[0]
        gyro = _to_body(m, ox, oy, oz)
        return Percept(joint_angles=angles,
                       gyro=np.array((math.degrees(gyro[0]), math.degrees(gyro[1]),
                                      math.degrees(gyro[2]))),
                       acc=np.array(self._accelerometer(v, m)),
                       torso_up=np.array((m[6], m[7], m[8])),
                       ball_rel=np.array(_to_body(m, bx - px, by - py, bz - pz)),
                       frp=self._force_perceptors())

    def _accelerometer(self, v: Vec3, m) -> Vec3:
        """(v_t - v_t-1)/dt - g in the torso frame, one step older than the rest (SimSpark)."""
        h = self._history
        h.append((v, m))
        if len(h) > 3:
            del h[0]
        if len(h) < 3:
            return _to_body(m, 0.0, 0.0, _GRAVITY)
        (v0, _), (v1, m1) = h[0], h[1]
        return _to_body(m1, (v1[0] - v0[0]) / _CYCLE, (v1[1] - v0[1]) / _CYCLE,
                        (v1[2] - v0[2]) / _CYCLE + _GRAVITY)

    def _force_perceptors(self) -> dict[str, ForceReading]:
        w = self.world
        sums: dict[int, list[float]] = {}  # link -> [f, mag * point, mag] summed, flat
        for cp in self._contacts(bodyA=w.robot, bodyB=w.ground):
            link = cp[3]
            if link not in self._link_sensor:
                continue
            (nx, ny, nz), fn = cp[7], cp[9]
            (ax, ay, az), fa = cp[11], cp[10]
            (bx, by, bz), fb = cp[13], cp[12]
            fx, fy, fz = nx * fn + ax * fa + bx * fb, ny * fn + ay * fa + by * fb, \
                nz * fn + az * fa + bz * fb
            mag = math.sqrt(fx * fx + fy * fy + fz * fz)
            qx, qy, qz = cp[5]
            s = sums.get(link)
            if s is None:
                sums[link] = [fx, fy, fz, mag * qx, mag * qy, mag * qz, mag]
            else:
                s[0] += fx
                s[1] += fy
                s[2] += fz
                s[3] += mag * qx
                s[4] += mag * qy
                s[5] += mag * qz
                s[6] += mag
        if not sums:
            return {}
        out = {}
        for (link, s), state in zip(sums.items(), self._link_states(w.robot, list(sums))):
            (lx, ly, lz), m = state[0], self._matrix(state[1])
            mag = s[6]
            px, py, pz = (s[3] / mag, s[4] / mag, s[5] / mag) if mag > 0 else (lx, ly, lz)
            out[self._link_sensor[link]] = ForceReading(
                c=np.array(_to_body(m, px - lx, py - ly, pz - lz)),
                f=np.array(_to_body(m, s[0], s[1], s[2])))
        return out
