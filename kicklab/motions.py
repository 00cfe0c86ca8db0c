"""The scripted motions played alone: standing still and stepping in place (the gait's check).

A run beams the robot (stand pose) to the field centre with SimSpark's beam noise (+-5 cm,
+-10 deg, seeded), lets it settle, then stands still or steps in place for a while;
``run_motion`` says whether it fell and how far it drifted.
"""

from __future__ import annotations

import numpy as np

from kicklab.agent import AngleAgent
from kicklab.gait import stand_pose, step_in_place_table
from kicklab.robot import get_robot
from kicklab.world import World

MOTIONS = ("stand", "step")
SETTLE_CYCLES = 25


def run_motion(robot: str, motion: str, seed: int, seconds: float) -> tuple[bool, float]:
    """(fell, horizontal drift in m) of one seeded run."""
    spec = get_robot(robot)
    world = World(spec)
    agent = AngleAgent(world)
    stand = stand_pose(spec)
    table = step_in_place_table(spec) if motion == "step" else stand[None, :]
    world.set_pose(stand)
    world.beam(0.0, 0.0, 0.0, rng=np.random.default_rng(seed), noise=True)
    world.place_ball(5.0, 5.0)
    p = world.cycle()
    for _ in range(SETTLE_CYCLES):
        p = agent.play(p, stand)
    start = world.torso_pose()[0]
    fell = False
    for k in range(int(seconds / 0.02)):
        p = agent.play(p, table[k % len(table)])
        if p.torso_up[2] < 0.5:
            fell = True
            break
    drift = float(np.linalg.norm((world.torso_pose()[0] - start)[:2]))
    world.close()
    return fell, drift
