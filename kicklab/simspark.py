"""Drive the world exactly as a SimSpark agent drives rcssserver3d.

Each cycle the agent sends target velocities keyed by effector name (``rle4``
...; rad/s, persisting until changed) and gets that cycle's percept keyed by
perceptor name in SimSpark's units: ``HJ`` joint angles in degrees, ``GYR``
deg/s, ``ACC`` m/s^2, ``FRP`` contact point ``c`` (m) and force ``f`` (N),
sent only for bodies in contact.  The two-cycle timing is the world's
(``command_delay = 1``): a command answering percept k first shows in percept
k + 2.  ``beam`` and the trainer-like ``move_ball`` / ``set_joint_angles``
place robot and ball, so an existing SimSpark motion (a keyframe, a recorded
command file) can be replayed command for command.
"""

from __future__ import annotations

import math

import numpy as np

from kicklab.errors import KicklabError
from kicklab.robot import get_robot
from kicklab.sensors import Percept
from kicklab.world import CYCLE, PhysicsSettings, World


class SimSparkSession:
    """One agent's view of the world, SimSpark message semantics."""

    def __init__(self, robot: str = "naotoe", physics: PhysicsSettings | None = None) -> None:
        self.spec = get_robot(robot)
        self.world = World(self.spec, physics)
        self._effectors = {j.effector: i for i, j in enumerate(self.spec.joints)}
        self._perceptors = [j.perceptor for j in self.spec.joints]
        self.cycles = 0

    def step(self, commands: dict[str, float] | None = None) -> dict:
        """Send this cycle's effector commands (rad/s); return the next percept."""
        cmd = np.full(len(self._effectors), np.nan)
        for name, value in (commands or {}).items():
            if name not in self._effectors:
                raise KicklabError(f"unknown effector {name!r}; valid: "
                                   f"{', '.join(self._effectors)}")
            cmd[self._effectors[name]] = float(value)
        self.world.motors.command(cmd)
        self.cycles += 1
        return self._message(self.world.cycle())

    def _message(self, p: Percept) -> dict:
        return {
            "time": round(self.cycles * CYCLE, 2),
            "HJ": {n: math.degrees(a) for n, a in zip(self._perceptors, p.joint_angles)},
            "GYR": {"torso": p.gyro.tolist()},
            "ACC": {"torso": p.acc.tolist()},
            "FRP": {n: {"c": r.c.tolist(), "f": r.f.tolist()} for n, r in p.frp.items()},
        }

    def beam(self, x: float, y: float, rot_deg: float = 0.0, noise: bool = False,
             seed: int | None = None) -> None:
        """SimSpark's beam effector (left team): torso to (x, y, 0.4), facing rot_deg."""
        self.world.beam(x, y, rot_deg, rng=np.random.default_rng(seed), noise=noise)

    def move_ball(self, x: float, y: float, z: float | None = None,
                  velocity=(0.0, 0.0, 0.0)) -> None:
        """Trainer command: put the ball somewhere with a velocity."""
        self.world.place_ball(x, y, z, velocity)

    def set_joint_angles(self, angles_deg: dict[str, float]) -> None:
        """Trainer-like: set joint angles (degrees, by perceptor or effector name)."""
        q = self.world.joint_angles()
        for name, deg in angles_deg.items():
            key = name.replace("j", "e", 1) if name not in self._effectors else name
            if key not in self._effectors:
                raise KicklabError(f"unknown joint {name!r}")
            q[self._effectors[key]] = math.radians(deg)
        self.world.set_pose(q)

    def close(self) -> None:
        """Release the physics client."""
        self.world.close()
