"""Speed of the kick world: control cycles/s, overhead over raw stepping, episodes/s.

    python benchmarks/env_speed.py [--robot naotoe] [--cycles 3000] [--episodes 60]
                                   [--substeps 1] [--bank-uses 4]

1. cycles/s of the full control cycle with the robot moving (stepping in
   place): the angle agent's command, ``World.cycle()`` (motors, drag, physics,
   all perceptors) and the Table I observation;
2. raw ``stepSimulation`` of the same world replaying the same motor commands,
   measured in the same run: the ratio is kicklab's overhead;
3. full-scenario kick episodes/s (beam, step in place, trigger, 18 kick cycles
   with the bundled keyframe kick, recovery to 88 cycles, ball end) with 1 and
   2 processes; then the same with the start-state bank (``kicklab.startbank``:
   each saved trigger state serves ``--bank-uses`` resets).

Cycle rates are CPU time (``time.process_time``) of one process, the two
measured alternately in chunks of 50 cycles from the same saved states;
episode rates are wall time.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import time

import numpy as np
import pybullet

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.kicks import load_kick
from kicklab.layout import ObservationBuilder
from kicklab.world import CYCLE, PhysicsSettings


def control_cycles(robot: str, cycles: int, physics: PhysicsSettings | None = None,
                   chunk: int = 50) -> tuple[float, float, float, list[np.ndarray]]:
    """Cycles/s of the full cycle, of raw stepping replaying it, and of raw stepping plus
    only the PyBullet reads the perceptors need (the floor of any Python env); CPU time.

    The three alternate every ``chunk`` cycles from the same saved state, so slow
    drifts of the machine's speed hit them alike.
    """
    env = make_env(robot, "straight", physics=physics)
    env.reset(seed=0)
    obs = ObservationBuilder(env.spec_robot)
    commands, t_full, t_raw, t_reads = [], 0.0, 0.0, 0.0
    for start in range(0, cycles, chunk):
        before = env.world.snapshot()
        t, done = _full_cycles(env, obs, start, min(chunk, cycles - start))
        after = env.world.snapshot()
        env.world.restore(before)
        t_raw += _raw_cycles(env.world, done)
        env.world.restore(before)
        t_reads += _raw_cycles(env.world, done, reads=True)
        t_full += t
        env.world.restore(after)
        for snap in (before, after):
            env.world.discard(snap)
        commands += done
    env.close()
    return cycles / t_full, cycles / t_raw, cycles / t_reads, commands


def _full_cycles(env, obs: ObservationBuilder, first: int, n: int) -> tuple[float, list]:
    sc, commands = env.scenario, []
    t0 = time.process_time()
    for k in range(first, first + n):
        sc.agent.act(sc.percept, sc.gait[k % len(sc.gait)])
        sc.percept = env.world.cycle()
        obs.build(sc.percept, 0.0, 0.0, 20.0, CYCLE)
        commands.append(env.world.motors.velocity.copy())
    return time.process_time() - t0, commands


def _raw_cycles(w, commands: list[np.ndarray], reads: bool = False) -> float:
    """CPU seconds to replay ``commands``; with ``reads`` also the perceptors' PyBullet reads:
    joint states, torso pose and velocity, ball pose, foot-ground contacts, the contacted
    feet's link states (what ``SensorReader.read`` asks PyBullet for, without its algebra)."""
    c = w.client
    feet = [w.link_index[s.body] for s in w.spec.force_sensors]
    t0 = time.process_time()
    for v in commands:
        c.setJointMotorControlArray(w.robot, w.joint_ids, pybullet.VELOCITY_CONTROL,
                                    targetVelocities=v, forces=w.motors.forces)
        for _ in range(w.physics.substeps):
            c.stepSimulation()
        if reads:
            c.getJointStates(w.robot, w.joint_ids)
            c.getMatrixFromQuaternion(c.getBasePositionAndOrientation(w.robot)[1])
            c.getBaseVelocity(w.robot)
            c.getBasePositionAndOrientation(w.ball)
            touching = {cp[3] for cp in c.getContactPoints(bodyA=w.robot, bodyB=w.ground)}
            if touching:
                c.getLinkStates(w.robot, [f for f in feet if f in touching])
    return time.process_time() - t0


def _episodes(args: tuple[str, int, int, int, int]) -> tuple[int, int, float]:
    robot, first_seed, n, substeps, bank_uses = args
    env = make_env(robot, "straight", physics=PhysicsSettings(substeps=substeps),
                   start_state_uses=bank_uses)
    kick = load_kick("keyframe") if robot == "naotoe" else None
    cycles, t0 = 0, time.perf_counter()
    for seed in range(first_seed, first_seed + n):
        if kick is not None:
            run_episode(env, kick, seed)
        else:
            env.reset(seed=seed)
            done = False
            while not done:
                done = env.step(np.zeros(env.action_space.shape))[2]
        cycles += env.scenario.cycle
    env.close()
    return n, cycles, time.perf_counter() - t0


def episodes_per_second(robot: str, episodes: int, processes: int, substeps: int = 1,
                        bank_uses: int = 1) -> tuple[float, float]:
    """(episodes/s, mean cycles per episode) with ``processes`` worker processes.

    ``cycles per episode`` counts the scenario's cycles, restored walk-ins included.
    """
    per = episodes // processes
    jobs = [(robot, 1000 * i, per, substeps, bank_uses) for i in range(processes)]
    t0 = time.perf_counter()
    with mp.get_context("spawn").Pool(processes) as pool:
        out = pool.map(_episodes, jobs)
    wall = time.perf_counter() - t0
    n = sum(o[0] for o in out)
    return n / wall, sum(o[1] for o in out) / n


def main() -> None:
    """Print the speed table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robot", default="naotoe")
    ap.add_argument("--cycles", type=int, default=3000)
    ap.add_argument("--episodes", type=int, default=60)
    ap.add_argument("--substeps", type=int, default=PhysicsSettings().substeps)
    ap.add_argument("--bank-uses", type=int, default=4)
    args = ap.parse_args()
    if args.cycles < 1 or args.episodes < 0:
        ap.error("--cycles must be >= 1 and --episodes >= 0")
    full, raw, reads, _ = control_cycles(args.robot, args.cycles,
                                         PhysicsSettings(substeps=args.substeps))
    print(f"robot {args.robot}, substeps {args.substeps}")
    print("| measure | value |\n|---|---|")
    print(f"| control cycles/s, robot stepping in place (1 core) | {full:,.0f} |")
    print(f"| raw stepSimulation cycles/s, same motion (1 core) | {raw:,.0f} |")
    print(f"| env overhead over raw stepping | {100 * (raw / full - 1):.1f}% |")
    print(f"| raw stepping + the perceptors' PyBullet reads only (1 core) | {reads:,.0f} |")
    print(f"| overhead of those reads alone (the floor of a Python env) | "
          f"{100 * (raw / reads - 1):.1f}% |")
    if args.episodes == 0:
        return
    for uses, label in ((1, ""), (args.bank_uses, f", state bank ({args.bank_uses} uses)")):
        for procs in (1, 2):
            eps, cyc = episodes_per_second(args.robot, args.episodes, procs, args.substeps, uses)
            print(f"| full-scenario episodes/s{label}, {procs} process(es) | {eps:.1f} "
                  f"({cyc:.0f} cycles/episode) |")


if __name__ == "__main__":
    main()
