"""Are the kicks' ball impacts physical?  Launch speed, striking speed, penetration, step.

    python benchmarks/impacts.py [--kicks ppo keyframe] [--seeds 20] [--fine 4]

For each kick and seed: plays the episode at the default physics, takes the world's full
state at the trigger (every body's pose and velocity, every joint's angle and rate, the
motors' targets and queued commands) and plays the same motor commands from that state
again at ``--fine`` times as many physics substeps.  Per run: the ball's launch speed
(its top speed within 10 cycles of the cycle it starts moving), the striking speed (the
fastest robot point within 3 cm of the ball at the end of that cycle or the one before;
with a 20 ms cycle that is a lower bound of the speed at impact), their ratio (an ideal impact with
restitution e on an infinitely heavy foot gives at most 1 + e; SimSpark's e is 0.8),
the deepest penetration of a robot body into the ball, and over the kick's cycles the
most any joint stood past a stop and the fastest joint rate (the motors' cap is 6.14
rad/s; a stop's bounce returns a joint at its approach speed).  Prints one row per kick:
the means and worst cases, and the launch speed at the fine step against the default.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.kicks import load_kick
from kicklab.world import PhysicsSettings

WINDOW = 10  #: cycles after the first contact in which the launch speed is taken
NEAR = 0.03  #: m: robot points this close to the ball count as striking it
MOVING = 0.1  #: m/s: the ball is launched in the first cycle it moves faster


def capture(world) -> dict:
    """The world's full dynamic state (and the motors' and sensors' Python state)."""
    c = world.client
    joints = c.getJointStates(world.robot, world.joint_ids)
    return {"base": c.getBasePositionAndOrientation(world.robot),
            "base_vel": c.getBaseVelocity(world.robot),
            "joints": [(s[0], s[1]) for s in joints],
            "ball": c.getBasePositionAndOrientation(world.ball),
            "ball_vel": c.getBaseVelocity(world.ball),
            "motors": world.motors.snapshot(), "sensors": world.sensors.snapshot()}


def transplant(world, state: dict) -> None:
    """Put ``state`` (from ``capture``) into another world of the same robot."""
    c = world.client
    c.resetBasePositionAndOrientation(world.robot, *state["base"])
    c.resetBaseVelocity(world.robot, *state["base_vel"])
    for jid, (q, dq) in zip(world.joint_ids, state["joints"]):
        c.resetJointState(world.robot, jid, q, dq)
    c.resetBasePositionAndOrientation(world.ball, *state["ball"])
    c.resetBaseVelocity(world.ball, *state["ball_vel"])
    world.motors.restore(state["motors"])
    world.sensors.restore(state["sensors"])


def point_speed(world, link: int, point) -> float:
    """Speed of the robot's material point ``point`` (world frame) on ``link``, m/s."""
    c = world.client
    if link < 0:
        v, w = (np.array(x) for x in c.getBaseVelocity(world.robot))
        com = np.array(c.getBasePositionAndOrientation(world.robot)[0])
    else:
        st = c.getLinkState(world.robot, link, computeLinkVelocity=1)
        com, v, w = np.array(st[0]), np.array(st[6]), np.array(st[7])
    return float(np.linalg.norm(v + np.cross(w, np.asarray(point) - com)))


def contact_sample(world) -> tuple[float, float]:
    """(fastest robot point within ``NEAR`` of the ball m/s, deepest penetration m), now."""
    speed, depth = 0.0, 0.0
    for cp in world.client.getClosestPoints(world.robot, world.ball, NEAR):
        speed = max(speed, point_speed(world, cp[3], cp[5]))
        depth = max(depth, -cp[8])
    return speed, depth


def record_kick(kick_name: str, seed: int, physics: PhysicsSettings | None = None):
    """Play one episode; (state at the trigger, commands from it on, the result)."""
    env = make_env("naotoe", "straight", physics=physics)
    world = env.unwrapped.world
    kick = load_kick(kick_name, "naotoe")
    log, state = [], {}
    command = world.motors.command

    def logged(v):
        log.append((world.time_cycles, np.array(v, dtype=float)))
        command(v)

    def hook(info):
        if info.phase == "kick" and "at" not in state:
            state.update(capture(world), at=world.time_cycles)

    world.motors.command = logged
    result = run_episode(env, kick, seed, on_cycle=hook)
    env.close()
    commands = [cmd for t, cmd in log if t >= state["at"]]
    return state, commands, result


def play_from(state: dict, commands: list, physics: PhysicsSettings) -> dict:
    """Play ``commands`` from ``state`` in a new world with ``physics``; the impact figures."""
    from kicklab.robot import get_robot
    from kicklab.world import World

    world = World(get_robot("naotoe"), physics)
    try:
        transplant(world, state)
        speeds, strikes, depths, past, rates = [], [], [], [], []
        for cmd in commands + [np.full(len(world.joint_ids), np.nan)] * WINDOW:
            world.motors.command(cmd)
            world.cycle()
            strike, depth = contact_sample(world)
            speeds.append(float(np.linalg.norm(world.ball_state()[1])))
            strikes.append(strike)
            depths.append(depth)
            q, dq = world.sensors.last_angles, world.sensors.last_rates
            past.append(float(np.max(np.maximum(q - world.stops.upper, world.stops.lower - q))))
            rates.append(float(np.abs(dq).max()))
    finally:
        world.close()
    joints = {"past_stop_deg": max(0.0, np.degrees(max(past))), "top_rate": max(rates)}
    moving = [i for i, v in enumerate(speeds) if v > MOVING]
    if not moving:
        return {"launch": 0.0, "strike": 0.0, "ratio": 0.0, "depth_mm": 0.0, **joints}
    first = moving[0]
    launch = max(speeds[first:first + WINDOW])
    strike = max(strikes[max(first - 1, 0):first + 1])
    return {"launch": launch, "strike": strike, "ratio": launch / max(strike, 1e-6),
            "depth_mm": 1e3 * max(depths), **joints}


def measure(kick_name: str, seeds: list[int], fine: int, physics: PhysicsSettings) -> dict:
    """Per-seed impact figures at ``physics`` and at ``fine`` x its substeps."""
    finer = replace(physics, substeps=physics.substeps * fine)
    rows = []
    for seed in seeds:
        state, commands, _ = record_kick(kick_name, seed, physics)
        base, refined = play_from(state, commands, physics), play_from(state, commands, finer)
        rows.append((base, refined))
    return rows


def summary(name: str, rows) -> str:
    base = {k: np.array([r[0][k] for r in rows]) for k in rows[0][0]}
    fine = np.array([r[1]["launch"] for r in rows])
    hit = base["launch"] > 0
    ok = hit & (fine > 0)
    change = np.abs(base["launch"][ok] / fine[ok] - 1.0) if ok.any() else np.zeros(1)
    return (f"| {name} | {len(rows)} | {base['launch'].mean():.2f} | {base['strike'].mean():.2f} "
            f"| {base['ratio'].mean():.2f} / {base['ratio'].max():.2f} "
            f"| {base['depth_mm'].mean():.1f} / {base['depth_mm'].max():.1f} "
            f"| {fine.mean():.2f} | {100 * np.mean(change):.0f}% / {100 * np.max(change):.0f}% "
            f"| {int(hit.sum() - ok.sum())} | {base['past_stop_deg'].max():.1f} "
            f"| {base['top_rate'].max():.1f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kicks", nargs="+", default=["ppo", "keyframe"])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=900_000_000)
    ap.add_argument("--fine", type=int, default=4)
    ap.add_argument("--substeps", type=int, default=PhysicsSettings().substeps)
    args = ap.parse_args()
    physics = replace(PhysicsSettings(), substeps=args.substeps)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    print("| kick | kicks | launch m/s | strike m/s | launch / strike mean / max "
          "| penetration mm mean / max | launch at fine step m/s | launch change mean / max "
          "| missed at fine step | most past a stop deg | top joint rate rad/s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in args.kicks:
        print(summary(name, measure(name, seeds, args.fine, physics)), flush=True)
    print(f"\nsubsteps {args.substeps}, fine step x{args.fine}")


if __name__ == "__main__":
    main()
