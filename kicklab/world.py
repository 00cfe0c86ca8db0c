"""One PyBullet world with SimSpark's ground, ball, field and one robot.

Every call goes through the world's own ``BulletClient``; the global pybullet
connection is never used.  ``cycle()`` advances exactly one 20 ms SimSpark
cycle as ``substeps`` equal physics steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from kicklab.ball import (
    BallSpec,
    BallStep,
    add_ball,
    add_ball_ground,
    bullet_bounce_threshold,
)
from kicklab.bullet import c_stdout_silenced, connect, pybullet
from kicklab.guard import NEAR, PhysicsGuard
from kicklab.motors import HingeMotors, JointStops
from kicklab.paths import urdf_path
from kicklab.robot import RobotSpec
from kicklab.sensors import Percept, SensorReader

CYCLE = 0.02  #: SimSpark cycle, s
GRAVITY = 9.81
BEAM_HEIGHT = 0.4  #: torso centre height after a beam (AgentRadius), m
FIELD_LENGTH, FIELD_WIDTH = 30.0, 20.0
GOAL_WIDTH, GOAL_DEPTH, GOAL_HEIGHT = 2.1, 0.6, 0.8


from kicklab.ball import BALL, GOALS, GROUND_BALL, GROUND_ROBOT, ROBOT  # noqa: E402,F401


@dataclass(frozen=True)
class PhysicsSettings:
    """Stepping and solver settings; the defaults are the measured choice (BENCHMARKS.md)."""

    substeps: int = 2  #: 10 ms physics steps (BENCHMARKS.md: replays, impacts)
    solver_iterations: int = 50
    global_cfm: float = 1e-5  #: SimSpark's $physicsGlobalCFM
    foot_friction: float = 1.0
    #: soft foot-ground contact, N/m and N*s/m: SimSpark's soft ERP 0.4, CFM 1e-4 at 20 ms
    foot_stiffness: float = 2.0e5
    foot_damping: float = 6.0e3
    #: toe-ground contact: calibrated (SimSpark's rsg gives the toe the foot's values) so that
    #: the rest forces split as measured in SimSpark (16.5 N foot / 6.1 N toe); with the foot's
    #: values Bullet's contact points put 7.4 N on each toe
    toe_stiffness: float = 9.0e4
    toe_damping: float = 6.0e3
    command_delay: int = 1  #: physics cycles a command waits (SimSpark: 1 -> seen at k+2)
    #: SimSpark's bouncing stops (``kicklab.motors.JointStops``); False = Bullet's limits,
    #: the world before 2026-12-23, for comparison only
    simspark_stops: bool = True
    ball: BallSpec = field(default_factory=BallSpec)


@dataclass(frozen=True)
class WorldSnapshot:
    """A saved simulation state (PyBullet ``saveState``) plus the Python-side state."""

    state_id: int
    time_cycles: int
    motors: tuple
    sensors: tuple


class World:
    """Ground, ball, optional field and goals, one robot, SimSpark motors and sensors."""

    def __init__(self, spec: RobotSpec, physics: PhysicsSettings | None = None,
                 with_field: bool = False) -> None:
        self.spec = spec
        self.physics = physics or PhysicsSettings()
        self.client = connect()
        self._closed = False
        with c_stdout_silenced():  # choosing the solver prints a banner
            self._setup_engine()
        self.ground = self._add_grounds()
        self.ball = self._add_ball()
        self.robot = self._add_robot()
        self.goals = self._add_goals() if with_field else []
        if with_field:
            self._add_field_lines()
        self.joint_ids = [self._joint_index[j.effector] for j in spec.joints]
        self.motors = HingeMotors(spec, self.physics.command_delay)
        self.stops = JointStops(spec, CYCLE, enabled=self.physics.simspark_stops)
        self.sensors = SensorReader(self)
        self.time_cycles = 0
        self._ball_step = BallStep(self.client, self.ball, self.ball_ground, self.physics.ball,
                                   CYCLE / self.physics.substeps)
        self._set_motors = self.client.setJointMotorControlArray
        self._step = self.client.stepSimulation
        self._ball_velocity = self.client.getBaseVelocity
        #: checks every cycle; the env clears it when a kick starts (``kicklab.guard``)
        self.guard = PhysicsGuard(spec)

    # --- construction -------------------------------------------------------------
    def _setup_engine(self) -> None:
        p, c = self.physics, self.client
        c.setGravity(0, 0, -GRAVITY)
        c.setTimeStep(CYCLE / p.substeps)
        # Bullet's Dantzig LCP solver is, like ODE's dWorldStep, a direct solver:
        # the iterative default lets loaded joints creep by degrees per second.
        c.setPhysicsEngineParameter(numSolverIterations=p.solver_iterations,
                                    constraintSolverType=pybullet.CONSTRAINT_SOLVER_LCP_DANTZIG,
                                    globalCFM=p.global_cfm, minimumSolverIslandSize=1024,
                                    restitutionVelocityThreshold=bullet_bounce_threshold(
                                        p.ball, CYCLE / p.substeps),
                                    deterministicOverlappingPairs=1)

    def _add_grounds(self) -> int:
        """The plane the robot stands on; the ball gets its own (``kicklab.ball``)."""
        c = self.client
        shape = c.createCollisionShape(pybullet.GEOM_PLANE)
        visual = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=[40, 40, 0.0005],
                                     visualFramePosition=[0, 0, -0.0006],
                                     rgbaColor=[0.2, 0.55, 0.2, 1])
        ground = c.createMultiBody(0, shape, visual)
        c.setCollisionFilterGroupMask(ground, -1, GROUND_ROBOT, ROBOT)
        c.changeDynamics(ground, -1, lateralFriction=self.physics.foot_friction, restitution=0.0)
        self.ball_ground = add_ball_ground(c, self.physics.ball, shape)
        return ground

    def _add_ball(self) -> int:
        return add_ball(self.client, self.physics.ball)

    def _add_robot(self) -> int:
        c = self.client
        flags = pybullet.URDF_USE_INERTIA_FROM_FILE
        robot = c.loadURDF(str(urdf_path(self.spec.urdf_file)), [0, 0, BEAM_HEIGHT], flags=flags)
        self._joint_index, self.link_index = {}, {self.spec.torso: -1}
        for i in range(c.getNumJoints(robot)):
            info = c.getJointInfo(robot, i)
            self._joint_index[info[1].decode()] = i
            self.link_index[info[12].decode()] = i
        c.changeDynamics(robot, -1, linearDamping=0.0, angularDamping=0.0)
        if self.physics.simspark_stops:  # the stops are kicklab.motors.JointStops
            for i in range(c.getNumJoints(robot)):
                c.changeDynamics(robot, i, jointLimitForce=0.0)
        for link in self.link_index.values():
            c.setCollisionFilterGroupMask(robot, link, ROBOT, GROUND_ROBOT | BALL | GOALS)
            c.changeDynamics(robot, link, lateralFriction=self.physics.foot_friction,
                             restitution=1.0, jointDamping=0.0)
        # Bullet turns stiffness k and damping d into ERP = dt k / (dt k + d) and
        # CFM = 1 / (dt k + d): SimSpark's soft ERP 0.4 and CFM 1e-4 at 20 ms.
        ph = self.physics
        for s in self.spec.force_sensors:
            toe = s.body.endswith("toe")
            c.changeDynamics(robot, self.link_index[s.body],
                             contactStiffness=ph.toe_stiffness if toe else ph.foot_stiffness,
                             contactDamping=ph.toe_damping if toe else ph.foot_damping)
        return robot

    def _box(self, half, pos, rgba, collide=True) -> int:
        c = self.client
        shape = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half) if collide else -1
        vis = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=rgba)
        body = c.createMultiBody(0, shape, vis, basePosition=pos)
        if collide:
            c.setCollisionFilterGroupMask(body, -1, GOALS, ROBOT | BALL)
            c.changeDynamics(body, -1, restitution=1.0)
        return body

    def _add_goals(self) -> list[int]:
        """Goal posts, back walls and top plates at x = +-15 (simspark-nao.md section 9)."""
        bodies, white = [], [0.95, 0.95, 0.95, 1]
        for sx in (1, -1):
            cx = sx * (FIELD_LENGTH / 2 + GOAL_DEPTH / 2)
            for sy in (1, -1):
                bodies.append(self._box([0.3, 0.02, 0.4], [cx, sy * 1.07, 0.4], white))
            bodies.append(self._box([0.02, 1.05, 0.4], [sx * 15.58, 0, 0.4], [0.8, 0.8, 0.8, 1]))
            bodies.append(self._box([0.3, 1.09, 0.02], [cx, 0, 0.82], white))
        return bodies

    def _add_field_lines(self) -> None:
        """Visual-only white lines of the 30 x 20 m field (no physics)."""
        w, hl, hw, line = [1, 1, 1, 1], FIELD_LENGTH / 2, FIELD_WIDTH / 2, 0.025
        segments = [([hl, line, 0.001], [0, hw, 0]), ([hl, line, 0.001], [0, -hw, 0]),
                    ([line, hw, 0.001], [hl, 0, 0]), ([line, hw, 0.001], [-hl, 0, 0]),
                    ([line, hw, 0.001], [0, 0, 0])]
        for sx in (1, -1):
            segments += [([line, 3.0, 0.001], [sx * 13.2, 0, 0]),
                         ([0.9, line, 0.001], [sx * 14.1, 3.0, 0]),
                         ([0.9, line, 0.001], [sx * 14.1, -3.0, 0])]
        for half, pos in segments:
            self._box(half, pos, w, collide=False)
        for k in range(24):
            a = 2 * math.pi * k / 24
            self._box([line, 0.26, 0.001], [2 * math.cos(a), 2 * math.sin(a), 0], w,
                      collide=False)

    # --- stepping -------------------------------------------------------------------
    def cycle(self) -> Percept:
        """Advance one 20 ms cycle: realize due commands, step physics, read the percept."""
        sensors = self.sensors
        motor = self.motors.realize(sensors.last_angles)
        velocities, forces = self.stops.apply(motor, sensors.last_angles, sensors.last_rates)
        self._set_motors(self.robot, self.joint_ids, pybullet.VELOCITY_CONTROL,
                         targetVelocities=velocities.tolist(), forces=forces)
        for _ in range(self.physics.substeps):
            self._ball_step.before()
            self._step()
            self._ball_step.after()
        self.time_cycles += 1
        percept = self.sensors.read()
        self.guard.check(percept.joint_angles, self._ball_velocity(self.ball)[0],
                         self.striking_speed())
        return percept

    def striking_speed(self) -> float:
        """The fastest robot point within ``guard.NEAR`` of the ball, m/s (0: none).  The
        broadphase first: a robot without a link in the ball's box grown by ``NEAR`` has no
        point that near, and most cycles end there."""
        c, fastest = self.client, 0.0
        lo, hi = c.getAABB(self.ball)
        near = c.getOverlappingObjects([v - NEAR for v in lo], [v + NEAR for v in hi]) or ()
        if not any(body == self.robot for body, _ in near):
            return 0.0
        for cp in c.getClosestPoints(self.robot, self.ball, NEAR):
            link = cp[3]
            if link < 0:
                v, w = c.getBaseVelocity(self.robot)
                com = c.getBasePositionAndOrientation(self.robot)[0]
            else:
                st = c.getLinkState(self.robot, link, computeLinkVelocity=1)
                com, v, w = st[0], st[6], st[7]
            r = np.asarray(cp[5]) - com
            fastest = max(fastest, float(np.linalg.norm(np.asarray(v) + np.cross(w, r))))
        return fastest

    # --- placement --------------------------------------------------------------------
    def beam(self, x: float, y: float, yaw_deg: float = 0.0,
             rng: np.random.Generator | None = None, noise: bool = False) -> None:
        """SimSpark's beam: torso centre to (x, y, 0.4), pure yaw, all velocities zeroed.

        ``yaw_deg`` = 0 faces +x (the opponent goal).  With ``noise`` SimSpark's
        beam noise is added: +-0.05 m in x and y, +-10 deg in yaw (uniform).
        """
        if noise:
            rng = rng or np.random.default_rng()
            x += 0.05 * rng.uniform(-1, 1)
            y += 0.05 * rng.uniform(-1, 1)
            yaw_deg += 10.0 * rng.uniform(-1, 1)
        c = self.client
        yaw = math.radians(yaw_deg) - math.pi / 2  # body +y is forward
        c.resetBasePositionAndOrientation(self.robot, [x, y, BEAM_HEIGHT],
                                          c.getQuaternionFromEuler([0, 0, yaw]))
        c.resetBaseVelocity(self.robot, [0, 0, 0], [0, 0, 0])
        angles = self.joint_angles()
        for jid, a in zip(self.joint_ids, angles):
            c.resetJointState(self.robot, jid, a, 0.0)
        self.motors.reset(hold=True)
        self.sensors.reset()

    def set_pose(self, angles: np.ndarray) -> None:
        """Set every joint angle (rad, spec order) with zero velocity (a trainer's move)."""
        for jid, a in zip(self.joint_ids, angles):
            self.client.resetJointState(self.robot, jid, float(a), 0.0)
        self.motors.reset(hold=True)
        self.sensors.reset()

    def place_ball(self, x: float, y: float, z: float | None = None,
                   velocity=(0.0, 0.0, 0.0), spin=(0.0, 0.0, 0.0)) -> None:
        """Put the ball at (x, y, z) with a velocity and spin (trainer's ball command)."""
        z = self.physics.ball.rest_height if z is None else z
        self.client.resetBasePositionAndOrientation(self.ball, [x, y, z], [0, 0, 0, 1])
        self.client.resetBaseVelocity(self.ball, list(velocity), list(spin))

    def joint_angles(self) -> np.ndarray:
        """True joint angles now, rad, spec order."""
        states = self.client.getJointStates(self.robot, self.joint_ids)
        return np.array([s[0] for s in states])

    def ball_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Ball position, linear velocity and angular velocity in the world frame."""
        pos = self.client.getBasePositionAndOrientation(self.ball)[0]
        v, w = self.client.getBaseVelocity(self.ball)
        return np.array(pos), np.array(v), np.array(w)

    def torso_height_and_up_z(self) -> tuple[float, float]:
        """Torso centre height (m) and the z component of its up axis (1 when upright)."""
        pos, (x, y, _, _) = self.client.getBasePositionAndOrientation(self.robot)
        return pos[2], 1.0 - 2.0 * (x * x + y * y)

    def torso_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Torso centre position and its rotation matrix (world from body)."""
        pos, quat = self.client.getBasePositionAndOrientation(self.robot)
        rot = np.array(self.client.getMatrixFromQuaternion(quat)).reshape(3, 3)
        return np.array(pos), rot

    def snapshot(self) -> WorldSnapshot:
        """Snapshot the simulation and the motor and sensor state (``restore``, ``discard``)."""
        return WorldSnapshot(self.client.saveState(), self.time_cycles, self.motors.snapshot(),
                             self.sensors.snapshot())

    def restore(self, snap: WorldSnapshot) -> None:
        """Return to a ``snapshot``: the next cycles repeat those that followed it exactly."""
        self.client.restoreState(stateId=snap.state_id)
        self.time_cycles = snap.time_cycles
        self.motors.restore(snap.motors)
        self.sensors.restore(snap.sensors)

    def discard(self, snap: WorldSnapshot) -> None:
        """Free a ``snapshot``'s memory in the physics server."""
        self.client.removeState(snap.state_id)

    def save_state(self) -> int:
        """Snapshot the whole simulation in memory (PyBullet saveState)."""
        return self.client.saveState()

    def restore_state(self, state_id: int) -> None:
        """Restore a snapshot taken by ``save_state``."""
        self.client.restoreState(stateId=state_id)

    @property
    def closed(self) -> bool:
        """True once ``close`` was called."""
        return self._closed

    def close(self) -> None:
        """Disconnect; safe to call twice."""
        if not self._closed:
            self._closed = True
            self.client.disconnect()
