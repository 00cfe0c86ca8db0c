"""SimSpark's ball in PyBullet: body, contacts, drag and the roll-out law.

The ball touches its own ground plane (collision group ``GROUND_BALL``): Bullet
multiplies restitutions, so one plane could not give the ball-ground contact
its own behaviour, ball-foot 0.8 and foot-ground 0 at once; two coincident
planes filtered by collision group can.  Bullet's ball-ground contact is
inelastic, and ``BallStep`` solves a landing ball's bounce in closed form.
Drag (SimSpark's DragController) is applied as a force and torque before
every physics step.

Calibration (``shared/specs/simspark-measured.md``): with the defaults below
the roll-out distances after 1, 2, 4 and 8 s for v0 = 1..8 m/s are within
0.7 % of SimSpark's with 1, 2 or 4 substeps (``benchmarks/fidelity.py``), and
the ball rests at SimSpark's z = 0.04027.

Roll-out law: a ball rolling without slipping on the ground is slowed only by
drag, ``dv/dt = -v / tau`` with ``1/tau = (c_lin + c_ang / r**2) / (1.4 m)``
(the 1.4 m is m + I/r**2 of a solid sphere).  ``predict_rest_offset`` gives
where such a ball will be after t seconds, and ``is_rolling_on_ground`` says
when that prediction applies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kicklab.bullet import pybullet

# Collision groups: a pair collides if (group_a & mask_b) and (group_b & mask_a).
ROBOT, BALL, GROUND_ROBOT, GROUND_BALL, GOALS = 1, 2, 4, 8, 16

#: Bullet caps the combined friction of a contact pair at 10 (btManifoldResult).
BULLET_MAX_FRICTION = 10.0
#: How far a resting ball sinks into its plane with the Dantzig solver, m (measured).
BULLET_REST_PENETRATION = 1.0e-5
#: The cycle the roll-out law is discretised with by default, s (world.CYCLE).
_CYCLE = 0.02
_GRAVITY = 9.81


@dataclass(frozen=True)
class BallSpec:
    """SimSpark's ball (ball.rsg) and its contact as modelled here.

    Deviations from SimSpark's parameters, and why:

    * ``friction`` 10 instead of SimSpark's mu = infinity: 10 is the most
      Bullet allows (it clamps the product of both bodies' frictions at 10).
      With mu = 1 a ball given 8 m/s slides for 5 cycles before it rolls and
      ends 12 % too far; with 10 it rolls after one cycle up to 6.9 m/s
      (two cycles above), as in SimSpark.
    * No force-dependent slip: SimSpark's ball-ground slip 0.3025 leaves a
      small permanent slip that lets its ball roll 0.6 % further (a model of
      ODE's step with and without that slip gives 0.6770 vs 0.6727 v0 after
      8 s; SimSpark measured 0.6768).  Bullet has no per-contact slip, so
      kicklab's ball stops 0.6 % short; the drag constants are left at
      SimSpark's values rather than tuned to hide this.
    * Rigid instead of soft ball contacts: Bullet's Dantzig (MLCP) solver, the
      one ``kicklab.world`` uses, ignores the per-contact CFM that
      ``contactStiffness`` maps to (a ball rests 0.01 mm deep whatever the
      stiffness), while the ERP it maps to still acts and pumps energy into
      bounces.  So ``soft_contact`` is off by default; SimSpark's equivalent
      springs are kept below for the sequential-impulse solver.
    * ``rest_height``: SimSpark's ball rests 1.73 mm deep (0.73 mm soft-contact
      compression plus ODE's 1 mm surface layer).  The rigid contact cannot
      sink, so the ball's own ground plane is lowered by
      ``radius - rest_height - BULLET_REST_PENETRATION``: the ball centre
      rests at SimSpark's height and rolls on its full 0.042 m radius, while
      robots stand on their own plane at z = 0.
    * ``max_spin`` 10000 rad/s: PyBullet clamps a multibody base's angular
      speed at ``maxJointVelocity`` = 100 rad/s by default, which a ball
      rolling faster than 4.2 m/s exceeds (8 m/s is 190 rad/s).
    * Drag is SimSpark's (linear 0.01, angular 5e-5) applied as an external
      force and torque before each physics step, not Bullet's damping.
    * Bounces: above 0.8 m/s as in SimSpark, but with the restitutions the
      server's ball shows, not its bounce parameter 0.8 (its soft contact, CFM
      0.05, ERP 0.5, returns less).  ``restitution`` (on the ground) and
      ``robot_restitution`` (on the robot; Bullet multiplies it by the robot's
      1.0) were fitted together with CMA-ES at 2 substeps
      (``benchmarks/fit_ball.py``) to the recorded drop M10a, the rebound off a
      standing toe M9c and the slow kick M7a, and checked on M10b, M9b and M7d
      (BENCHMARKS.md).  Landings on the ground are solved in closed form by
      ``BallStep`` (``solve_landing``), not by Bullet, whose step bounced the
      ball back too high.  Bullet tests the bounce threshold on, and scales,
      the approach speed *after* this step's gravity, ``g * dt`` faster than
      ODE does.
    """

    radius: float = 0.042
    mass: float = 0.026
    linear_drag: float = 0.01  #: N per m/s
    angular_drag: float = 0.00005  #: N*m per rad/s
    #: effective bounce on the ground, fitted (SimSpark's bounce parameter is 0.8, but its
    #: soft contact, CFM 0.05, returns ~0.60 of the speed)
    restitution: float = 0.684
    #: effective bounce on the robot (Bullet multiplies it by the robot's 1.0), fitted
    robot_restitution: float = 0.717
    bounce_velocity: float = 0.8  #: m/s; slower impacts do not bounce
    friction: float = BULLET_MAX_FRICTION
    rest_height: float = 0.04027  #: ball centre at rest on the ground (SimSpark), m
    max_spin: float = 10000.0  #: PyBullet maxJointVelocity of the ball, rad/s
    soft_contact: bool = False  #: apply the springs below (no effect with Dantzig)
    #: soft ball-robot contact (SimSpark ERP 0.55, CFM 0.02505 at 20 ms)
    robot_stiffness: float = 1097.8
    robot_damping: float = 17.96
    #: soft ball-ground contact (SimSpark ERP 0.35, CFM 0.05 at 20 ms)
    ground_stiffness: float = 350.0
    ground_damping: float = 13.0

    @property
    def ground_offset(self) -> float:
        """How far below z = 0 the ball's own ground plane lies, m."""
        return self.radius - self.rest_height - BULLET_REST_PENETRATION

    @property
    def inertia(self) -> float:
        """Moment of inertia of the solid sphere, kg*m^2."""
        return 0.4 * self.mass * self.radius ** 2

    @property
    def roll_decay(self) -> float:
        """Decay rate 1/tau of a ball rolling without slipping, 1/s (about 1.053)."""
        r = self.radius
        return (self.linear_drag + self.angular_drag / r ** 2) / (self.mass + self.inertia / r ** 2)


def _series(k_total: float, k_other: float) -> float:
    """Stiffness that, in series with ``k_other``, gives ``k_total``."""
    return 1.0 / (1.0 / k_total - 1.0 / k_other)


def add_ball_ground(client, spec: BallSpec, plane_shape: int) -> int:
    """A plane that only the ball touches, ``spec.ground_offset`` below z = 0."""
    ground = client.createMultiBody(0, plane_shape, -1,
                                    basePosition=[0, 0, -spec.ground_offset])
    client.setCollisionFilterGroupMask(ground, -1, GROUND_BALL, BALL)
    # Inelastic in Bullet: ``BallStep`` solves the bounces of a landing ball itself.
    client.changeDynamics(ground, -1, lateralFriction=1.0, restitution=0.0)
    if spec.soft_contact:
        k_ground = _series(spec.ground_stiffness, spec.robot_stiffness)
        client.changeDynamics(ground, -1, contactStiffness=k_ground, contactDamping=0.0)
    return ground


def add_ball(client, spec: BallSpec) -> int:
    """Create the ball at rest at (0, 0, rest_height) with SimSpark's mass, radius and contact."""
    shape = client.createCollisionShape(pybullet.GEOM_SPHERE, radius=spec.radius)
    visual = client.createVisualShape(pybullet.GEOM_SPHERE, radius=spec.radius,
                                      rgbaColor=[1, 1, 1, 1])
    ball = client.createMultiBody(spec.mass, shape, visual,
                                  basePosition=[0, 0, spec.rest_height])
    client.setCollisionFilterGroupMask(ball, -1, BALL, ROBOT | GROUND_BALL | GOALS)
    client.changeDynamics(ball, -1, linearDamping=0.0, angularDamping=0.0,
                          lateralFriction=spec.friction, restitution=spec.robot_restitution,
                          maxJointVelocity=spec.max_spin)
    if spec.soft_contact:
        client.changeDynamics(ball, -1, contactStiffness=spec.robot_stiffness,
                              contactDamping=spec.robot_damping)
    return ball


#: Below this speed (m/s, and rad/s of spin) the ball is at rest and ``BallStep`` skips its
#: drag: the drag there is under 1e-8 N, against 0.26 N of weight, and would move
#: the ball less than 10 um in 8 s.  A resting ball reads about 1e-8 m/s (1 substep).
DRAG_REST_SPEED = 1e-6
#: A ball higher than this above its rest height (m), or falling faster (m/s), is in the
#: air: ``BallStep`` then checks each step whether it meets the ground.
AIRBORNE_HEIGHT = 5e-4
AIRBORNE_FALL_SPEED = 0.1


@dataclass(frozen=True)
class Landing:
    """A free ball meeting the ground within one physics step, solved in closed form."""

    impact_speed: float  #: downward speed at the moment of contact, m/s
    impact_time: float  #: seconds into the step
    position: tuple[float, float, float]  #: at the end of the step
    velocity: tuple[float, float, float]
    spin: tuple[float, float, float]


def solve_landing(pos, vel, spin, step: float, spec: BallSpec) -> Landing | None:
    """Where a free ball that meets the ground during this step is at its end, or None.

    The flight is ballistic within the step (drag changes the speed by < 1 %
    per 20 ms and is left out).  Contact comes when the centre reaches
    ``rest_height``, at the speed ``sqrt(vz**2 + 2 g h)``.  SimSpark's contact
    then (mu = infinity) stops the contact point's slip: the ball leaves
    rolling, with ``rolling_velocity`` and the matching spin.  Above
    ``bounce_velocity`` the vertical speed turns into ``restitution`` times the
    impact speed and the ball flies on for the rest of the step; slower impacts
    end on the ground.
    """
    (x, y, z), (vx, vy, vz) = pos, vel
    h = z - spec.rest_height
    if z + vz * step - 0.5 * _GRAVITY * step * step > spec.rest_height:
        return None
    v_impact = math.sqrt(max(0.0, vz * vz + 2.0 * _GRAVITY * max(h, 0.0)))
    t_hit = min(step, max(0.0, (vz + v_impact) / _GRAVITY))
    rest = step - t_hit
    rx, ry = rolling_velocity(vel, spin, spec.radius)
    x_end, y_end = x + vx * t_hit + rx * rest, y + vy * t_hit + ry * rest
    if v_impact > spec.bounce_velocity:
        up = spec.restitution * v_impact
        z_end = spec.rest_height + up * rest - 0.5 * _GRAVITY * rest * rest
        vz_end = up - _GRAVITY * rest
    else:
        z_end, vz_end = spec.rest_height, 0.0
    wz = float(spin[2])
    return Landing(v_impact, t_hit, (x_end, y_end, z_end), (float(rx), float(ry), vz_end),
                   (float(-ry / spec.radius), float(rx / spec.radius), wz))


def free_flight(pos, vel, spin, step: float, spec: BallSpec) -> tuple[list, list, list]:
    """Position, velocity and spin after one step of free flight, as Bullet integrates it.

    Semi-implicit Euler (ODE's too): the velocity takes this step's gravity and
    drag (computed from the velocity before it), then the position moves by it.
    """
    k_lin, k_ang = spec.linear_drag / spec.mass, spec.angular_drag / spec.inertia
    v = [vel[0] * (1 - k_lin * step), vel[1] * (1 - k_lin * step),
         vel[2] * (1 - k_lin * step) - _GRAVITY * step]
    p = [pos[i] + v[i] * step for i in range(3)]
    return p, v, [w * (1 - k_ang * step) for w in spin]


class BallStep:
    """The ball's part of every physics step: SimSpark's drag, and its landings.

    ``before()`` (call before each physics step) applies drag and, for a ball in
    the air, remembers its state; ``after()`` then replaces Bullet's handling of
    a landing with ``solve_landing`` unless the ball touched anything but its
    ground in that step.  Bullet's own ball-ground contact is inelastic
    (``add_ball_ground``): at one step per 20 ms Bullet finds a falling ball's
    contact up to ~3 cm deep, applies restitution to the speed after the whole
    step's gravity and pushes the ball back out, so its bounces came back with
    restitution ~0.9-0.95 and a dropped ball hopped for 3 s (0.5 s at 8
    substeps); chipped kicks ended up to 10 % too far.  The closed form is exact
    at any step.  At rest the step costs one velocity read.
    """

    def __init__(self, client, ball: int, ground: int, spec: BallSpec, step: float) -> None:
        self.ball, self.ground, self.spec, self.step = ball, ground, spec, step
        self.linear, self.angular = spec.linear_drag, spec.angular_drag
        self._rest2 = DRAG_REST_SPEED ** 2
        self._air_z = spec.rest_height + AIRBORNE_HEIGHT
        self._client = client
        self._velocity = client.getBaseVelocity
        self._pose = client.getBasePositionAndOrientation
        self._force = client.applyExternalForce
        self._torque = client.applyExternalTorque
        self._falling: tuple | None = None
        self.landings = 0  #: landings solved so far

    def before(self) -> None:
        """Apply this step's drag; note the state of a ball in the air."""
        self._falling = None
        (vx, vy, vz), (wx, wy, wz) = self._velocity(self.ball)
        if vx * vx + vy * vy + vz * vz < self._rest2 and wx * wx + wy * wy + wz * wz < self._rest2:
            return
        pos, quat = self._pose(self.ball)
        lin, ang = self.linear, self.angular
        self._force(self.ball, -1, [-lin * vx, -lin * vy, -lin * vz], pos, pybullet.WORLD_FRAME)
        self._torque(self.ball, -1, [-ang * wx, -ang * wy, -ang * wz], pybullet.WORLD_FRAME)
        if pos[2] > self._air_z or vz < -AIRBORNE_FALL_SPEED:
            self._falling = (pos, quat, (vx, vy, vz), (wx, wy, wz))

    def after(self) -> None:
        """Redo a step in which a ball in the air met only its ground (``solve_landing``).

        A ball near the ground, not yet landing, may also have met it: Bullet's
        speculative contact slows a ball that would land in the next step.
        That step is redone as free flight (``free_flight``).
        """
        if self._falling is None:
            return
        contacts = self._client.getContactPoints(bodyA=self.ball)
        if any(c[2] != self.ground and c[8] <= 1e-4 for c in contacts):
            return
        pos, quat, vel, spin = self._falling
        landing = solve_landing(pos, vel, spin, self.step, self.spec)
        if landing is not None:
            new_pos, new_vel, new_spin = landing.position, landing.velocity, landing.spin
            self.landings += 1
        elif contacts:
            new_pos, new_vel, new_spin = free_flight(pos, vel, spin, self.step, self.spec)
        else:
            return
        self._client.resetBasePositionAndOrientation(self.ball, new_pos, quat)
        self._client.resetBaseVelocity(self.ball, new_vel, new_spin)


def bullet_bounce_threshold(spec: BallSpec, step: float) -> float:
    """Bullet restitution threshold that bounces exactly the impacts SimSpark bounces.

    ODE compares ``bounce_velocity`` with the approach speed at the start of
    the step, Bullet with the speed after this step's gravity: ``g * step``
    more.  With Bullet's threshold at 0.8 a ball hopping at about 0.79 m/s
    (3 cm high) at one substep bounces back as fast as it came, for ever.
    """
    return spec.bounce_velocity + _GRAVITY * step


# --- roll-out law -----------------------------------------------------------------

#: Time constant of kicklab's rolling ball at one substep, s: -dt / ln(1 - dt / tau)
#: with the drag law above; fits the simulated roll-out to 1e-4 (tests/test_ball.py).
#: SimSpark measured 0.9415 s.
ROLL_TAU = 0.9392
#: Below this speed SimSpark's ball is auto-disabled and stops, m/s.
STOP_SPEED = 0.0004


def roll_time_constant(spec: BallSpec | None = None, step: float = _CYCLE) -> float:
    """Time constant tau (s) of the simulated roll's exponential decay at physics step ``step``.

    The drag is explicit, so each step multiplies the speed by ``1 - step * k``
    with ``k = spec.roll_decay``; tau is the continuous equivalent.
    """
    k = (spec or BallSpec()).roll_decay
    return -step / math.log(1.0 - step * k)


def predict_rest_offset(velocity_xy, seconds: float, spec: BallSpec | None = None,
                        step: float = _CYCLE) -> np.ndarray:
    """Displacement (m, x and y) of a ball rolling on the ground, ``seconds`` from now.

    ``velocity_xy`` is the ball's horizontal velocity now (m/s), read after a
    physics step, with the ball rolling without slipping
    (``is_rolling_on_ground``).  The law is the simulation's own: every
    physics step of ``step`` seconds (0.02 / substeps) scales the velocity by
    ``q = 1 - step * k`` before moving the ball, so after n steps the ball has
    moved ``v * step * q * (1 - q**n) / (1 - q)``, i.e. ``v * tau' * (1 -
    exp(-t / tau))`` with tau = ``roll_time_constant`` (0.9392 s at one substep;
    SimSpark measured 0.9415 s).  ``seconds = inf`` gives where the ball stops:
    ``v * q / k`` (0.677 v for the ball just kicked from rest in SimSpark;
    kicklab's ball never stops dead, but after 8 s it has less than 0.03 % of
    its way left).
    """
    spec = spec or BallSpec()
    v = np.asarray(velocity_xy, dtype=float)[:2]
    k = spec.roll_decay
    q = 1.0 - step * k
    if math.isinf(seconds):
        frac = 1.0
    else:
        n = max(0.0, seconds / step)
        frac = 1.0 - q ** n
    return v * (q / k) * frac


def rolling_velocity(velocity, angvel, radius: float = 0.042) -> np.ndarray:
    """Horizontal velocity a ball on the ground will roll with once friction has stopped its slip.

    Friction acts at the contact point, so it conserves the ball's horizontal
    angular momentum about that point: ``v_roll = (v + 0.4 r (w x z)) / 1.4``
    for a solid sphere (e.g. v0 / 1.4 for a ball given v0 without spin).
    Drag is left out: the ball already rolls after its first physics step
    (up to 6.9 m/s of slip at one substep); that step's drag, acting on the
    velocity before it, slows it by ``step * (c_lin v + c_ang w / r) / m``
    more (0.8 % of v0 at 20 ms for a ball without spin).
    """
    v = np.asarray(velocity, dtype=float)
    w = np.asarray(angvel, dtype=float)
    spin_term = np.array([w[1], -w[0]]) * radius  # (w x z) * r, horizontal
    return (v[:2] + 0.4 * spin_term) / 1.4


def is_rolling_on_ground(pos, vel, angvel, radius: float = 0.042, *,
                         rest_height: float | None = None, height_tol: float = 0.002,
                         vz_tol: float = 0.05, slip_tol: float = 0.02) -> bool:
    """True when the ball lies on the ground and rolls without slipping.

    Then ``predict_rest_offset`` applies.  Conditions: its centre within
    ``height_tol`` of the rest height (``radius`` minus SimSpark's 1.73 mm
    sink unless ``rest_height`` is given), vertical speed under ``vz_tol``
    (not airborne nor bouncing), and the contact point's horizontal speed
    ``|v_xy - r (w x z)|`` under ``slip_tol + 1 %`` of the ball speed.
    """
    p, v, w = (np.asarray(a, dtype=float) for a in (pos, vel, angvel))
    z0 = radius - (BallSpec.radius - BallSpec.rest_height) if rest_height is None else rest_height
    if abs(p[2] - z0) > height_tol or abs(v[2]) > vz_tol:
        return False
    slip = v[:2] - radius * np.array([w[1], -w[0]])
    return bool(np.hypot(*slip) <= slip_tol + 0.01 * np.hypot(*v[:2]))
