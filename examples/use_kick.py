"""Play a kick (a trained ``.kick`` file, or a bundled kick name) in the straight task.

    python examples/use_kick.py runs/straight/kick.kick
"""

import sys

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.kicks import load_kick

kick = load_kick(sys.argv[1] if len(sys.argv) > 1 else "keyframe", "naotoe")
env = make_env(kick.robot, "straight")
for seed in range(3):
    r = run_episode(env, kick, seed)
    print(f"seed {seed}: {r.distance:.2f} m at {r.direction_deg:+.1f} deg, fell={r.fell}")
env.close()
