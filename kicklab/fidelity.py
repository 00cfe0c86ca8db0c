"""The world's own checks against the real SimSpark (``shared/specs/simspark-measured.md``).

SimSpark's measured figures (the ball's roll-out, rest height and bounce; the robot's rest
height, foot forces and accelerometer; the command latency and the speed clip) and the
measurements that give kicklab's values for them, each on a world it is handed: a ball
rolled, dropped, bounced or flown alone, the robot settled at rest, a joint commanded.
``benchmarks/fidelity.py`` tabulates them side by side; the tests hold them to their
tolerances.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kicklab.robot import MAX_SPEED, NAOTOE, get_robot
from kicklab.world import CYCLE, GRAVITY, PhysicsSettings, World

#: SimSpark roll-out: distance along x (m) after 1, 2, 4, 8 s for each v0 (m/s).
ROLL_TIMES = (1, 2, 4, 8)
SIMSPARK_ROLL = {
    1: (0.4432, 0.5962, 0.6674, 0.6768),
    2: (0.8864, 1.1925, 1.3349, 1.3539),
    3: (1.3296, 1.7887, 2.0023, 2.0309),
    5: (2.2160, 2.9812, 3.3372, 3.3848),
    8: (3.5456, 4.7699, 5.3395, 5.4157),
}
SIMSPARK_BALL_REST_Z = 0.04027
SIMSPARK_TORSO_Z = 0.383879
SIMSPARK_FOOT_FZ = 16.513
SIMSPARK_TOE_FZ = 6.080
SIMSPARK_ACC_Z = 9.810
SIMSPARK_LATENCY = 2  #: percepts after the one answered until the joint moves
SIMSPARK_SPEED_CLIP = MAX_SPEED  #: 6.1395 rad/s (6.132 measured for -10 commanded)

BALL_LANE = (-3.0, 3.0)  #: where roll-outs start, clear of the robot at the origin


def make_world(substeps: int = 1, command_delay: int = 1) -> World:
    """A NAOToe world with the default physics except the given substeps and delay."""
    return World(get_robot("naotoe"), PhysicsSettings(substeps=substeps,
                                                      command_delay=command_delay))


# --- ball -----------------------------------------------------------------------
def ball_rollout(world: World, v0: float, times=ROLL_TIMES) -> dict[float, float]:
    """Ball at rest on its ground, given (v0, 0, 0) without spin: x travelled after each time."""
    x0, y0 = BALL_LANE
    world.place_ball(x0, y0, world.physics.ball.rest_height)
    for _ in range(5):
        world.cycle()
    world.place_ball(x0, y0, world.physics.ball.rest_height, velocity=(v0, 0.0, 0.0))
    want = {round(t / CYCLE): t for t in times}
    out = {}
    for k in range(1, max(want) + 1):
        world.cycle()
        if k in want:
            out[want[k]] = float(world.ball_state()[0][0] - x0)
    return out


def ball_rest_height(world: World, cycles: int = 100) -> float:
    """Centre height of the ball placed at z = radius and left on the ground for ``cycles``.

    At one substep the 1.7 mm fall sinks it 2 mm deep and Bullet's contact ERP
    takes about 1 s to push it back to its rest height.
    """
    x0, y0 = BALL_LANE
    world.place_ball(x0, y0, world.physics.ball.radius)
    for _ in range(cycles):
        world.cycle()
    return float(world.ball_state()[0][2])


def ball_bounce(world: World, impact_speed: float) -> float:
    """Rebound speed / impact speed of a ball meeting the ground at ``impact_speed`` (m/s).

    The ball starts 1 mm above its rest height moving straight down, so it lands
    in the first step.  The rebound speed is the ball's speed at ground level
    after that step, ``sqrt(vz**2 + 2 g (z - rest))`` from its height and
    vertical speed (a free flight conserves it), so the gravity of the rest of
    the step does not count as lost bounce; 0 = no bounce.
    """
    x0, y0 = BALL_LANE
    spec = world.physics.ball
    start = spec.rest_height + 0.001
    world.place_ball(x0, y0, start, velocity=(0.0, 0.0, -impact_speed))
    world.cycle()
    pos, vel, _ = world.ball_state()
    if vel[2] <= 0.0:
        return 0.0
    impact = math.sqrt(impact_speed ** 2 + 2 * GRAVITY * 0.001)
    return math.sqrt(vel[2] ** 2 + 2 * GRAVITY * max(0.0, pos[2] - spec.rest_height)) / impact


def ball_drop(world: World, height: float = 0.15, seconds: float = 8.0
              ) -> tuple[list[float], float]:
    """A ball dropped from ``height`` (centre, m): its centre height after every cycle, and
    the seconds until it lies still on the ground (inf if it does not within ``seconds``)."""
    x0, y0 = BALL_LANE
    rest = world.physics.ball.rest_height
    world.place_ball(x0, y0, height)
    heights, settled = [], math.inf
    for i in range(int(seconds / CYCLE)):
        world.cycle()
        pos, vel, _ = world.ball_state()
        heights.append(float(pos[2]))
        if settled == math.inf and i > 5 and abs(vel[2]) < 0.01 and abs(pos[2] - rest) < 1e-3:
            settled = (i + 1) * CYCLE
    return heights, settled


# --- robot ----------------------------------------------------------------------
@dataclass
class RestState:
    """The robot after a beam and settling with every joint velocity 0."""

    torso_z: float
    torso_up_z: float
    forces: dict[str, float]  #: vertical force per FRP (lf, rf, lf1, rf1), N
    acc: np.ndarray


def robot_rest(world: World, seconds: float = 2.0) -> RestState:
    """Beam to (0, 0) in the zero pose, ball far away, all joint velocities 0 for ``seconds``."""
    world.place_ball(8.0, 8.0, world.physics.ball.rest_height)
    world.beam(0.0, 0.0)
    world.set_pose(np.zeros(len(world.joint_ids)))
    zero = np.zeros(len(world.joint_ids))
    for _ in range(round(seconds / CYCLE)):
        world.motors.command(zero)
        percept = world.cycle()
    pos, rot = world.torso_pose()
    forces = {name: percept.force(name) for name in ("lf", "rf", "lf1", "rf1")}
    return RestState(float(pos[2]), float(rot[2, 2]), forces, percept.acc.copy())


def _settled(world: World, cycles: int = 25):
    world.place_ball(8.0, 8.0, world.physics.ball.rest_height)
    world.beam(0.0, 0.0)
    world.set_pose(np.zeros(len(world.joint_ids)))
    zero = np.zeros(len(world.joint_ids))
    for _ in range(cycles):
        world.motors.command(zero)
        percept = world.cycle()
    return percept


def latency(world: World, joint: str = "he1", speed: float = 1.0,
            max_cycles: int = 6) -> tuple[int, float]:
    """Percepts until a velocity command answering percept k first moves the joint.

    The agent answers every percept, as in sync mode: the command after
    percept k, then "no message" (NaN) after each later one.  (A command
    given once and never followed by another ``command`` call stays queued
    with ``command_delay=1``: ``HingeMotors.realize`` releases a command only
    when a newer one arrives.)  Returns (n, step): the command shows first in
    percept k + n, and ``step`` is the angle change there in units of
    ``speed * CYCLE`` (1 = exactly one 20 ms step of the commanded motion).
    """
    i = [j.effector for j in world.spec.joints].index(joint)
    base = _settled(world).joint_angles[i]
    cmd = np.zeros(len(world.joint_ids))
    cmd[i] = speed
    silent = np.full(len(world.joint_ids), np.nan)
    world.motors.command(cmd)
    for n in range(1, max_cycles + 1):
        a = world.cycle().joint_angles[i]
        world.motors.command(silent)
        if abs(a - base) > 1e-4 * speed * CYCLE:
            return n, float((a - base) / (speed * CYCLE))
    return max_cycles + 1, 0.0


def speed_clip(world: World, joint: str = "he1", command: float = -10.0) -> float:
    """Joint speed (rad/s, magnitude) measured while ``command`` rad/s is held."""
    i = [j.effector for j in world.spec.joints].index(joint)
    _settled(world)
    cmd = np.zeros(len(world.joint_ids))
    cmd[i] = command
    angles = []
    for _ in range(6):
        world.motors.command(cmd)
        angles.append(world.cycle().joint_angles[i])
    return float(abs(angles[5] - angles[3]) / (2 * CYCLE))


# --- balls flown alone ------------------------------------------------------------------
FLIGHT_SECONDS = 8.0  #: a ball's end is where it is this long after its launch


def ball_world(substeps: int) -> World:
    """A world whose robot stands far from the origin, for flying balls alone."""
    world = World(NAOTOE, PhysicsSettings(substeps=substeps))
    world.beam(-10.0, 0.0)
    return world


def fly(world: World, pos: np.ndarray, vel: np.ndarray, spin: np.ndarray, cycles: int) -> float:
    """Horizontal distance from the origin after flying this ball alone for ``cycles``."""
    world.place_ball(float(pos[0]), float(pos[1]), float(pos[2]), tuple(vel), tuple(spin))
    for _ in range(cycles):
        world.cycle()
    end, _, _ = world.ball_state()
    return float(np.hypot(end[0], end[1]))


def drop_test(substeps: int, height: float = 0.15) -> tuple[list[float], float]:
    """(first bounce apexes of a ball dropped from ``height``, m; seconds until it rests)."""
    world = ball_world(substeps)
    rest = world.physics.ball.rest_height
    z, settled = ball_drop(world, height, FLIGHT_SECONDS)
    world.close()
    apexes = [z[i] for i in range(1, len(z) - 1)
              if z[i - 1] < z[i] >= z[i + 1] and z[i] > rest + 1e-3]
    return apexes[:4], settled


def launch_distance(world: World, speed: float, elevation_deg: float) -> float:
    """Distance (m) of the ball from its start 8 s after a launch at this speed and angle."""
    e = np.radians(elevation_deg)
    start = np.array([0.0, 0.0, world.physics.ball.rest_height])
    velocity = np.array([speed * np.cos(e), 0.0, speed * np.sin(e)])
    return fly(world, start, velocity, np.zeros(3), int(FLIGHT_SECONDS / CYCLE))
