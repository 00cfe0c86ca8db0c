"""The gymnasium ids of kicklab's envs, registered on ``import kicklab``.

Registering names an entry point only (``kicklab.env:KickEnv``): PyBullet and the robot
load when an env is made, not when kicklab is imported.
"""

from __future__ import annotations

import gymnasium as gym

#: gymnasium id -> (robot, task)
ENV_IDS = {f"kicklab/{r}-{t}-v0": (robot, task)
           for r, robot in (("NAOToe", "naotoe"), ("NAO", "nao"))
           for t, task in (("Straight", "straight"), ("MultiDir", "multidir"))}


def register_envs() -> None:
    """Register the gymnasium ids kicklab/{NAOToe,NAO}-{Straight,MultiDir}-v0 (once)."""
    for env_id, (robot, task) in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(env_id, entry_point="kicklab.env:KickEnv",
                         kwargs={"robot": robot, "task": task})
