"""The kick-limit, ball-flight and held-out benchmarks: launches, bounces, speed caps, lookup."""

import numpy as np
import pytest

from benchmarks.ball_flight import ball_world
from benchmarks.kick_limit import Chain, ball_end, swing_peak
from kicklab.ball import BallSpec
from kicklab.robot import NAOTOE


@pytest.fixture(scope="module")
def one_step_world():
    world = ball_world(1)
    yield world
    world.close()


def test_launch_farther_when_faster_and_chipped(one_step_world):
    """A faster launch ends farther, and a 30-degree chip beats a ground ball of equal speed."""
    world = one_step_world
    ground4, ground6 = ball_end(world, 4.0, 0.0), ball_end(world, 6.0, 0.0)
    chip6 = ball_end(world, 6.0, 30.0)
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


def test_dropped_ball_settles_alike_at_1_and_8_substeps():
    """A ball dropped 0.15 m rests within 1 s at 1 and 8 substeps, first apexes within 15 mm."""
    from benchmarks.ball_flight import drop_test

    (apex1, *_), settled1 = drop_test(1)
    (apex8, *_), settled8 = drop_test(8)
    rest = 0.04027
    assert settled1 < 1.0 and settled8 < 1.0
    assert abs(apex1 - apex8) < 0.015
    e = BallSpec().restitution
    assert np.sqrt((apex8 - rest) / (0.15 - rest)) == pytest.approx(e, abs=0.05)


def test_flying_a_rolling_ball_matches_roll_out():
    """A ball flown alone from rest height at 1 substep ends 0.677 m per m/s (fidelity table)."""
    from benchmarks.ball_flight import fly

    world = ball_world(1)
    end = fly(world, np.array([0.0, 0.0, 0.04027]), np.array([3.0, 0.0, 0.0]), np.zeros(3), 400)
    world.close()
    assert end == pytest.approx(0.677 * 3.0, rel=0.02)


def test_best_split_never_loses_to_either_kick():
    """keyframe_reach's two-kick split scores at least as well as either kick alone."""
    from benchmarks.keyframe_reach import best_split

    rng = np.random.default_rng(5)
    x = rng.uniform(-0.28, -0.15, 60)
    near, far = x > -0.24, x < -0.20
    t, n = best_split(x, near, far)
    assert n >= max(near.sum(), far.sum())
    assert n == int(np.where(x < t, far, near).sum())


def test_aim_slope_reads_a_followed_input_as_one():
    """trained_kicks' aim slope: 1 for kicks that follow the input, 0 for a constant kick."""
    from benchmarks.trained_kicks import aim_slope

    want = np.linspace(-30, 30, 13)
    assert aim_slope(want, want + 2.0) == pytest.approx(1.0)
    assert aim_slope(want, np.full(13, 3.0)) == pytest.approx(0.0)
