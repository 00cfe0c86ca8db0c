"""SimSpark's perceptors read from a PyBullet world.

Frames: every body-frame vector is in SimSpark's body frame (+x right,
+y forward, +z up).  Units: joint angles rad here (degrees in the SimSpark
message view, ``kicklab.agent``), gyro deg/s, accelerometer m/s^2 (+9.81 up at
rest), force resistance perceptors: contact point in m in the foot's (toe's)
own frame and force in N on that body, in that frame.

Contact forces are read after the last physics substep of the cycle; PyBullet
reports them as force (impulse / substep), so they are correct with substeps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from kicklab.world import World


@dataclass
class ForceReading:
    """One force resistance perceptor: contact point c (m) and force f (N), body frame."""

    c: np.ndarray
    f: np.ndarray


@dataclass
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


def _rotation(client, quat) -> np.ndarray:
    return np.array(client.getMatrixFromQuaternion(quat)).reshape(3, 3)


class SensorReader:
    """Builds a ``Percept`` from the world's state after a cycle."""

    def __init__(self, world: World) -> None:
        self.world = world
        spec = world.spec
        self.sensor_links = {s.name: world.link_index[s.body] for s in spec.force_sensors}
        self._link_sensor = {v: k for k, v in self.sensor_links.items()}
        self.last_angles: np.ndarray | None = None
        self._velocities: list[np.ndarray] = []
        self._rotations: list[np.ndarray] = []

    def reset(self) -> None:
        """Forget velocity history (after a beam or a state restore)."""
        self.last_angles = None
        self._velocities.clear()
        self._rotations.clear()

    def read(self) -> Percept:
        """The percept of the current state."""
        w, c = self.world, self.world.client
        angles = np.array([s[0] for s in c.getJointStates(w.robot, w.joint_ids)])
        self.last_angles = angles
        pos, quat = c.getBasePositionAndOrientation(w.robot)
        rot = _rotation(c, quat)
        v, omega = c.getBaseVelocity(w.robot)
        ball = np.array(c.getBasePositionAndOrientation(w.ball)[0])
        gyro = np.degrees(rot.T @ np.array(omega))
        return Percept(joint_angles=angles, gyro=gyro, acc=self._accelerometer(np.array(v), rot),
                       torso_up=rot[2, :].copy(), ball_rel=rot.T @ (ball - np.array(pos)),
                       frp=self._force_perceptors())

    def _accelerometer(self, v: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """(v_t - v_t-1)/dt - g in the torso frame, one step older than the rest (SimSpark)."""
        from kicklab.world import CYCLE, GRAVITY

        self._velocities.append(v)
        self._rotations.append(rot)
        if len(self._velocities) > 3:
            self._velocities.pop(0)
            self._rotations.pop(0)
        if len(self._velocities) < 3:
            return rot.T @ np.array([0.0, 0.0, GRAVITY])
        a = (self._velocities[1] - self._velocities[0]) / CYCLE + np.array([0, 0, GRAVITY])
        return self._rotations[1].T @ a

    def _force_perceptors(self) -> dict[str, ForceReading]:
        w, c = self.world, self.world.client
        sums: dict[int, list] = {}
        for cp in c.getContactPoints(bodyA=w.robot, bodyB=w.ground):
            link = cp[3]
            if link not in self._link_sensor:
                continue
            f = (np.array(cp[7]) * cp[9] + np.array(cp[11]) * cp[10]
                 + np.array(cp[13]) * cp[12])
            acc = sums.setdefault(link, [np.zeros(3), np.zeros(3), 0.0])
            mag = math.sqrt(float(f @ f))
            acc[0] += f
            acc[1] += mag * np.array(cp[5])
            acc[2] += mag
        out = {}
        for link, (f, cw, mag) in sums.items():
            state = c.getLinkState(w.robot, link)
            rot = _rotation(c, state[1])
            point = cw / mag if mag > 0 else np.array(state[0])
            out[self._link_sensor[link]] = ForceReading(
                c=rot.T @ (point - np.array(state[0])), f=rot.T @ f)
        return out
