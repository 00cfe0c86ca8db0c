"""What an 8 m kick needs from the foot, and what the NAOToe's leg can give.

    python -m benchmarks.kick_limit [--target 8] [--kick ppo] [--substeps 8]

Part 1, the ball: launches kicklab's ball (SimSpark's drag, bounce and rolling
friction, no spin) from its rest position at each speed and elevation, at 8 physics
substeps (``--substeps``; closer to converged than kicklab's default 1, see
``ball_flight``), and prints where it is 8 s later, and the slowest launch that
reaches ``--target`` metres at each elevation.  Part 2, the leg: holds the torso
fixed in the air (so balance costs nothing), winds the right leg back to its joint
limits and swings it forward with every pitch joint at full effort (10 N*m, capped
at 6.1395 rad/s, no latency), and records the fastest forward speed of any corner
of the foot and toe boxes.  A ball much lighter than the foot leaves at most about
(1 + e) times the foot's speed, e = 0.8 (SimSpark's bounce).  Part 3, the kinematic
caps: from the Jacobians at the poses the kick ``--kick`` passes through in its 18
learning cycles, the fastest forward speed any foot corner could have with every
joint at its speed cap (torques ignored): the right leg alone on a fixed torso, and
the whole chain from a fixed left foot (the support leg moving the torso too).
Together: whether the motor limits allow the target at all, and how far the kicks
found so far are from it.
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.fidelity import FLIGHT_SECONDS as SECONDS
from kicklab.fidelity import ball_world
from kicklab.fidelity import launch_distance as ball_end
from kicklab.kicks import load_kick
from kicklab.paths import urdf_path
from kicklab.robot import MAX_SPEED, MAX_TORQUE, NAOTOE
from kicklab.world import World

SPEEDS = (4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0)
ELEVATIONS = (0.0, 10.0, 20.0, 30.0, 45.0)
RESTITUTION = 0.8
SWING_JOINTS = ("rle3", "rle4", "rle5", "rle7")  #: right hip pitch, knee, ankle pitch, toe
FORWARD = np.array([0.0, 1.0, 0.0])  #: the robot's forward in its torso frame (body +y)


def slowest_launch(world: World, elevation_deg: float, target: float) -> float:
    """The launch speed (m/s, to 0.05) that ends ``target`` m away at this elevation."""
    lo, hi = 0.5, 30.0
    while hi - lo > 0.05:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ball_end(world, mid, elevation_deg) < target else (lo, mid)
    return hi


def box_corners(client, robot: int, link: int) -> np.ndarray:
    """The 8 corners of a link's collision box, in its centre-of-mass frame."""
    shape = client.getCollisionShapeData(robot, link)[0]
    half, offset = np.array(shape[3]) / 2.0, np.array(shape[5])
    return np.array([offset + half * np.array(s) for s in itertools.product((-1, 1), repeat=3)])


def foot_points(world: World) -> list[tuple[int, np.ndarray]]:
    """(link, local point) for every corner of the right foot and toe boxes."""
    links = [world.link_index[b] for b in ("rfoot", "rtoe")]
    return [(link, c) for link in links for c in box_corners(world.client, world.robot, link)]


def point_velocity(world: World, link: int, local: np.ndarray) -> np.ndarray:
    """World velocity of a point fixed in a link (coordinates in its centre-of-mass frame)."""
    c = world.client
    state = c.getLinkState(world.robot, link, computeLinkVelocity=1)
    rot = np.array(c.getMatrixFromQuaternion(state[1])).reshape(3, 3)  # inertial frame
    return np.array(state[6]) + np.cross(np.array(state[7]), rot @ local)


def forward_signs(world: World, forward: np.ndarray) -> dict[str, float]:
    """For each swing joint, the direction (+1/-1) that moves the toe tip ``forward``."""
    c, signs = world.client, {}
    link = world.link_index["rtoe"]
    for name in SWING_JOINTS:
        jid = world.joint_ids[[j.effector for j in world.spec.joints].index(name)]
        angle = c.getJointState(world.robot, jid)[0]
        before = np.array(c.getLinkState(world.robot, link)[4])
        c.resetJointState(world.robot, jid, angle + 0.01)
        after = np.array(c.getLinkState(world.robot, link)[4])
        c.resetJointState(world.robot, jid, angle)
        signs[name] = 1.0 if (after - before) @ forward > 0 else -1.0
    return signs


def hang_wound_up(world: World, step: float) -> tuple[list[int], list[float]]:
    """Hold the torso 1 m up, wind the swing joints back to their limits; (joint ids, the
    full-speed forward velocities to swing them with)."""
    c = world.client
    c.setPhysicsEngineParameter(fixedTimeStep=step, numSubSteps=0)
    c.resetBasePositionAndOrientation(world.robot, [0, 0, 1.0], [0, 0, 0, 1])
    c.createConstraint(world.robot, -1, -1, -1, pybullet.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                       [0, 0, 1.0])
    names = [j.effector for j in world.spec.joints]
    signs = forward_signs(world, FORWARD)
    ids = [world.joint_ids[names.index(n)] for n in SWING_JOINTS]
    for n, jid in zip(SWING_JOINTS, ids):
        joint = world.spec.joint(n)
        c.resetJointState(world.robot, jid, joint.lower if signs[n] > 0 else joint.upper, 0.0)
    return ids, [signs[n] * MAX_SPEED for n in SWING_JOINTS]


def swing_peak(seconds: float = 0.5, step: float = 0.001) -> tuple[float, float]:
    """(peak forward speed of any foot corner, m/s; peak speed in any direction)."""
    world = World(NAOTOE)
    ids, velocities = hang_wound_up(world, step)
    points = foot_points(world)
    best_fwd = best_any = 0.0
    for _ in range(int(seconds / step)):
        world.client.setJointMotorControlArray(world.robot, ids, pybullet.VELOCITY_CONTROL,
                                               targetVelocities=velocities,
                                               forces=[MAX_TORQUE] * len(ids))
        world.client.stepSimulation()
        for link, local in points:
            v = point_velocity(world, link, local)
            best_fwd = max(best_fwd, float(v @ FORWARD))
            best_any = max(best_any, float(np.linalg.norm(v)))
    world.close()
    return best_fwd, best_any


class Chain:
    """The NAOToe on a fixed torso, for Jacobians: how fast foot points can move at a pose."""

    def __init__(self) -> None:
        self.client = BulletClient(connection_mode=pybullet.DIRECT)
        c = self.client
        self.robot = c.loadURDF(str(urdf_path(NAOTOE.urdf_file)), [0, 0, 1], useFixedBase=True,
                                flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
        infos = [c.getJointInfo(self.robot, i) for i in range(c.getNumJoints(self.robot))]
        self.index = {info[1].decode(): info[0] for info in infos}
        self.link = {info[12].decode(): info[0] for info in infos}
        self.order = [self.index[j.effector] for j in NAOTOE.joints]
        legs = [j.effector for j in NAOTOE.joints if j.effector[1:3] == "le"]
        self.right = [self.index[e] for e in legs if e.startswith("r")]
        self.both = [self.index[e] for e in legs]

    def bounds(self, angles: np.ndarray) -> tuple[float, float]:
        """(right leg only, torso fixed; whole chain from a fixed left foot): the fastest
        forward speed (m/s) of any corner of the right foot or toe with every joint at
        its speed cap, from the Jacobians at this pose (spec-order angles, rad)."""
        c, q = self.client, [0.0] * len(self.order)
        for i, a in zip(self.order, angles):
            q[i] = float(a)
            c.resetJointState(self.robot, i, float(a))
        zero = [0.0] * len(q)
        left = self.link["lfoot"]
        jl, wl = (np.array(m) for m in c.calculateJacobian(self.robot, left, [0, 0, 0], q,
                                                            zero, zero))
        p_left = np.array(c.getLinkState(self.robot, left)[0])
        leg = chain = 0.0
        for body in ("rfoot", "rtoe"):
            link = self.link[body]
            state = c.getLinkState(self.robot, link)
            rot = np.array(c.getMatrixFromQuaternion(state[1])).reshape(3, 3)
            for corner in box_corners(c, self.robot, link):
                jr, _ = (np.array(m) for m in c.calculateJacobian(
                    self.robot, link, corner.tolist(), q, zero, zero))
                p = np.array(state[0]) + rot @ corner
                rel = jr - jl - np.cross(wl.T, p - p_left).T
                leg = max(leg, MAX_SPEED * float(np.abs(FORWARD @ jr[:, self.right]).sum()))
                chain = max(chain, MAX_SPEED * float(np.abs(FORWARD @ rel[:, self.both]).sum()))
        return leg, chain

    def close(self) -> None:
        """Disconnect."""
        self.client.disconnect()


def kick_poses(ref: str, seeds: list[int]) -> list[np.ndarray]:
    """Joint angles at every learning cycle of the kick ``ref`` on these seeds."""
    env, kick, poses = make_env("naotoe", "straight"), load_kick(ref, "naotoe"), []

    def hook(info) -> None:
        if info.phase == "kick":
            poses.append(info.world.joint_angles())

    for s in seeds:
        run_episode(env, kick, s, on_cycle=hook)
    env.close()
    return poses


def main() -> None:
    """Print the launch table and the leg's swing bound."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--target", type=float, default=8.0)
    ap.add_argument("--kick", default="ppo", help="kick whose poses part 3 uses")
    ap.add_argument("--substeps", type=int, default=8,
                    help="physics substeps for the ball's flights (1 bounces too long)")
    args = ap.parse_args()
    world = ball_world(args.substeps)
    print(f"ball distance after {SECONDS:g} s (m) at {args.substeps} substep(s), "
          "launch speed (rows) x elevation (columns)")
    print("  v m/s | " + " | ".join(f"{e:4.0f} deg" for e in ELEVATIONS))
    for v in SPEEDS:
        print(f"  {v:5.1f} | " + " | ".join(f"{ball_end(world, v, e):8.2f}" for e in ELEVATIONS))
    for e in ELEVATIONS:
        print(f"  slowest launch to {args.target:g} m at {e:g} deg: "
              f"{slowest_launch(world, e, args.target):.2f} m/s")
    world.close()
    fwd, anyway = swing_peak()
    print(f"leg swing, torso held, full effort: foot corner peak forward speed {fwd:.2f} m/s "
          f"(any direction {anyway:.2f}); ball bound (1 + e) v = {(1 + RESTITUTION) * fwd:.2f} m/s")
    chain = Chain()
    bounds = np.array([chain.bounds(p) for p in kick_poses(args.kick, [1, 2, 3])])
    chain.close()
    leg, whole = bounds.max(axis=0)
    print(f"kinematic caps over {args.kick}'s kick poses (3 kicks): right leg alone {leg:.2f} m/s, "
          f"whole chain from the support foot {whole:.2f} m/s (balls up to "
          f"{(1 + RESTITUTION) * leg:.1f} / {(1 + RESTITUTION) * whole:.1f} m/s)")


if __name__ == "__main__":
    main()
