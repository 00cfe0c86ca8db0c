"""Which action map learns better: ``centered`` (0 = start pose) or ``linear`` (the paper's)?

    python benchmarks/action_map.py [--steps 20000] [--seeds 0 1]

Trains SB3's PPO (paper defaults: lr 3e-4, gamma 0.99, 2 x 64 layers, n_steps
2048, 32 minibatches; initial policy std 0.05, as in the pool benchmarks) on the
NAOToe straight kick with each map, same seeds, and prints the mean reward,
ball distance and fall rate of the last 200 episodes and of the first 200.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.monitor import Monitor

from kicklab.env import make_env


class _Log(Monitor):
    """Monitor that also keeps each episode's distance and fall flag."""

    def __init__(self, env):
        super().__init__(env)
        self.kicks: list[tuple[float, float, bool]] = []

    def step(self, action):
        obs, reward, term, trunc, info = super().step(action)
        if term:
            self.kicks.append((reward, info["distance"], info["fell"]))
        return obs, reward, term, trunc, info


def run(action_map: str, steps: int, seed: int) -> list[tuple[float, float, bool]]:
    """Per-episode (reward, distance, fell) of one PPO run."""
    env = _Log(make_env("naotoe", "straight", action_map=action_map))
    model = PPO("MlpPolicy", env, learning_rate=3e-4, gamma=0.99, n_steps=2048,
                batch_size=64, seed=seed, verbose=0,
                policy_kwargs={"net_arch": [64, 64], "log_std_init": math.log(0.05)})
    model.learn(total_timesteps=steps)
    env.close()
    return env.kicks


def _summary(rows) -> str:
    r = np.array(rows, dtype=float)
    return (f"reward {r[:, 0].mean():6.2f}  distance {r[:, 1].mean():5.2f} m  "
            f"falls {r[:, 2].mean():.0%}")


def main() -> None:
    """Print the comparison."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    args = ap.parse_args()
    for action_map in ("centered", "linear"):
        for seed in args.seeds:
            kicks = run(action_map, args.steps, seed)
            print(f"{action_map:8s} seed {seed}: first 200: {_summary(kicks[:200])} | "
                  f"last 200: {_summary(kicks[-200:])} ({len(kicks)} episodes)", flush=True)


if __name__ == "__main__":
    main()
