"""Invariants of the kick scenario around the learning cycles."""

import numpy as np
import pytest

from kicklab.env import make_env, with_scenario
from kicklab.episodes import run_episode
from kicklab.kicks import load_kick


@pytest.mark.parametrize("seed", [0, 1])
def test_predicted_ball_end_matches_simulation(seed):
    """The ball end predicted by the roll-out law is within 3% (or 3 cm) of simulating 8 s."""
    kick = load_kick("keyframe", "naotoe")
    ends = []
    for mode in ("predict", "simulate"):
        env = make_env("naotoe", "straight", scenario=with_scenario(ball_end=mode))
        ends.append(run_episode(env, kick, seed).ball_end)
        env.close()
    gap = float(np.linalg.norm(ends[0] - ends[1]))
    assert gap <= max(0.03, 0.03 * float(np.linalg.norm(ends[1]))), ends


def test_stable_cycles_bounded():
    """Stable cycles are at most 88 and equal 88 exactly when the robot did not fall."""
    env = make_env("naotoe", "straight")
    kick = load_kick("keyframe", "naotoe")
    for seed in range(3):
        r = run_episode(env, kick, seed)
        assert 0 <= r.stable_cycles <= 88 and (r.stable_cycles == 88) == (not r.fell)
    env.close()


def test_start_offset_in_rectangle():
    """The robot is beamed inside the start rectangle behind the ball."""
    env = make_env("naotoe", "straight", scenario=with_scenario(start_x=(-0.2, -0.2),
                                                                  start_y=(0.05, 0.05)))
    env.reset(seed=0)
    x, y, _ = env.world.torso_pose()[0]
    assert abs(x + 0.2) < 0.06 and abs(y - 0.05) < 0.06  # walked in place about 1 s
    env.close()


def _recovery_air(recovery: str, seed: int = 2) -> list[bool]:
    """Per recovery cycle: whether the right foot carries no force."""
    env = make_env("naotoe", "straight", scenario=with_scenario(recovery=recovery))
    air = []

    def hook(info):
        if info.phase == "recover":
            air.append(env.scenario.right_force() == 0.0)

    r = run_episode(env, load_kick("keyframe", "naotoe"), seed, on_cycle=hook)
    env.close()
    assert not r.fell
    return air


def test_recovery_stand_keeps_the_feet_down():
    """After the kick, "step" keeps lifting the right foot longer than "stand", whose feet
    are both down once the kick's sway has died (its last 12 cycles)."""
    step, stand = _recovery_air("step"), _recovery_air("stand")
    assert sum(step) > sum(stand)
    assert not any(stand[-12:])


def test_unknown_recovery_is_an_error():
    """A recovery other than step or stand is refused, naming the choices."""
    with pytest.raises(ValueError, match="step, stand"):
        with_scenario(recovery="hop")
