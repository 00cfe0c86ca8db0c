"""The kick-limit and held-out benchmarks: ball launches, the leg's speed caps, kick lookup."""

import numpy as np
import pytest

from benchmarks.kick_limit import Chain, ball_end, swing_peak
from kicklab.robot import NAOTOE
from kicklab.world import World


@pytest.fixture(scope="module")
def ball_world():
    world = World(NAOTOE)
    world.beam(-10.0, 0.0)
    yield world
    world.close()


def test_launch_farther_when_faster_and_chipped(ball_world):
    """A faster launch ends farther, and a 30-degree chip beats a ground ball of equal speed."""
    ground4, ground6 = ball_end(ball_world, 4.0, 0.0), ball_end(ball_world, 6.0, 0.0)
    chip6 = ball_end(ball_world, 6.0, 30.0)
    assert ground6 > ground4 > 0.0
    assert chip6 > ground6
    assert ground6 == pytest.approx(0.677 * 6.0, rel=0.05)  # the fidelity table's roll-out


def test_chain_cap_contains_leg_cap():
    """The whole-chain speed cap (support leg moving too) is at least the leg-alone cap."""
    chain = Chain()
    leg, whole = chain.bounds(np.zeros(len(NAOTOE.joints)))
    chain.close()
    assert 0.0 < leg <= whole


def test_swing_peak_under_speed_caps():
    """Swinging the hanging leg at full effort moves the foot forward, under its caps."""
    forward, anyway = swing_peak(seconds=0.3)
    assert 1.0 < forward <= anyway
    assert anyway < 20.0


def test_trained_kicks_reads_robot_and_task():
    """The held-out benchmark takes robot and task from the kick itself, bundled or a file."""
    from benchmarks.trained_kicks import kick_robot_task

    assert kick_robot_task("keyframe") == ("naotoe", "straight")
    assert kick_robot_task("keyframe-nao") == ("nao", "straight")
    assert kick_robot_task("ppo") == ("naotoe", "straight")
