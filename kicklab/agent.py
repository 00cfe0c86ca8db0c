"""The agent side: turning target angles into SimSpark velocity commands.

``AngleAgent`` plays joint-angle targets through the SimSpark pipeline the way
a SimSpark agent does: it sees only percepts, answers each with a target
velocity per joint, and compensates the command still in flight.
"""

from __future__ import annotations

import numpy as np

from kicklab.motors import angle_controller
from kicklab.sensors import Percept
from kicklab.world import CYCLE, World


class AngleAgent:
    """Drives one world's joints toward target angles at bounded speeds."""

    def __init__(self, world: World, gain: float = 1.0) -> None:
        self.world = world
        self.gain = gain
        self.max_speed = world.motors.max_speed.copy()

    def act(self, percept: Percept, targets: np.ndarray,
            speeds: np.ndarray | None = None) -> np.ndarray:
        """Command velocities toward ``targets`` (rad) at most ``speeds`` (rad/s); return them."""
        speeds = self.max_speed if speeds is None else np.minimum(speeds, self.max_speed)
        v = angle_controller(targets, speeds, percept.joint_angles,
                             self.world.motors.in_flight(), CYCLE, self.gain)
        self.world.motors.command(v)
        return v

    def play(self, percept: Percept, targets: np.ndarray,
             speeds: np.ndarray | None = None) -> Percept:
        """One cycle: act on ``percept`` and advance the world; return the next percept."""
        self.act(percept, targets, speeds)
        return self.world.cycle()
