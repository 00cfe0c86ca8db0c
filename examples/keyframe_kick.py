"""Play the bundled keyframe kick in the straight kick task and print each outcome.

    python examples/keyframe_kick.py
"""

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.kicks import load_kick

env = make_env("naotoe", "straight")  # same as gymnasium.make("kicklab/NAOToe-Straight-v0")
kick = load_kick("keyframe", "naotoe")
for seed in range(5):
    r = run_episode(env, kick, seed)
    print(f"seed {seed}: {r.distance:.2f} m at {r.direction_deg:+.1f} deg, fell={r.fell}")
env.close()
