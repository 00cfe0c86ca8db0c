"""SimSpark's ball in PyBullet: body, contacts, drag and the roll-out law.

The ball touches its own ground plane (collision group ``GROUND_BALL``): Bullet
multiplies restitutions, so one plane could not give ball-ground 0.8,
ball-foot 0.8 and foot-ground 0 at once; two coincident planes filtered by
collision group can.  Drag (SimSpark's DragController) is applied as a force
and torque before every physics step.
"""

from __future__ import annotations

from dataclasses import dataclass

import pybullet

# Collision groups: a pair collides if (group_a & mask_b) and (group_b & mask_a).
ROBOT, BALL, GROUND_ROBOT, GROUND_BALL, GOALS = 1, 2, 4, 8, 16


@dataclass(frozen=True)
class BallSpec:
    """SimSpark's ball (ball.rsg) and its contact as modelled here."""

    radius: float = 0.042
    mass: float = 0.026
    linear_drag: float = 0.01  #: N per m/s
    angular_drag: float = 0.00005  #: N*m per rad/s
    restitution: float = 0.8
    bounce_velocity: float = 0.8  #: m/s; slower impacts do not bounce
    friction: float = 1.0
    #: soft ball-robot contact (SimSpark ERP 0.55, CFM 0.02505 at 20 ms)
    robot_stiffness: float = 1097.8
    robot_damping: float = 17.96
    #: soft ball-ground contact (SimSpark ERP 0.35, CFM 0.05 at 20 ms)
    ground_stiffness: float = 350.0
    ground_damping: float = 13.0


def _series(k_total: float, k_other: float) -> float:
    """Stiffness that, in series with ``k_other``, gives ``k_total``."""
    return 1.0 / (1.0 / k_total - 1.0 / k_other)



def add_ball_ground(client, spec: BallSpec, plane_shape: int) -> int:
    """A plane z = 0 that only the ball touches, with the ball-ground softness."""
    ground = client.createMultiBody(0, plane_shape, -1)
    client.setCollisionFilterGroupMask(ground, -1, GROUND_BALL, BALL)
    k_ground = _series(spec.ground_stiffness, spec.robot_stiffness)
    client.changeDynamics(ground, -1, lateralFriction=1.0, restitution=1.0,
                          contactStiffness=k_ground, contactDamping=0.0)
    return ground


def add_ball(client, spec: BallSpec) -> int:
    """Create the ball at (0, 0, r) with SimSpark's mass, radius and contact."""
    shape = client.createCollisionShape(pybullet.GEOM_SPHERE, radius=spec.radius)
    visual = client.createVisualShape(pybullet.GEOM_SPHERE, radius=spec.radius,
                                      rgbaColor=[1, 1, 1, 1])
    ball = client.createMultiBody(spec.mass, shape, visual, basePosition=[0, 0, spec.radius])
    client.setCollisionFilterGroupMask(ball, -1, BALL, ROBOT | GROUND_BALL | GOALS)
    client.changeDynamics(ball, -1, linearDamping=0.0, angularDamping=0.0,
                          lateralFriction=spec.friction, restitution=spec.restitution,
                          contactStiffness=spec.robot_stiffness,
                          contactDamping=spec.robot_damping, maxJointVelocity=10000.0)
    return ball


def apply_ball_drag(client, ball: int, spec: BallSpec) -> None:
    """SimSpark's drag: F = -linear_drag * v, tau = -angular_drag * omega (world frame)."""
    v, w = client.getBaseVelocity(ball)
    pos = client.getBasePositionAndOrientation(ball)[0]
    client.applyExternalForce(ball, -1, [-spec.linear_drag * x for x in v], pos,
                              pybullet.WORLD_FRAME)
    client.applyExternalTorque(ball, -1, [-spec.angular_drag * x for x in w],
                               pybullet.WORLD_FRAME)
