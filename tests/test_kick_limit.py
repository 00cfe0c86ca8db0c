"""Ball flights (kicklab.fidelity: launches, drops, a ball flown alone), a kick's robot and
task as the engine reads them, and the aim slope (kicklab.aiming)."""

import numpy as np
import pytest

from kicklab.aiming import aim_slope
from kicklab.ball import BallSpec
from kicklab.evaluation import kick_info
from kicklab.fidelity import ball_world, drop_test, fly, launch_distance


@pytest.fixture(scope="module")
def one_step_world():
    world = ball_world(1)
    yield world
    world.close()


def test_launch_farther_when_faster_and_chipped(one_step_world):
    """A faster launch ends farther, and a 30-degree chip beats a ground ball of equal speed."""
    world = one_step_world
    ground4, ground6 = launch_distance(world, 4.0, 0.0), launch_distance(world, 6.0, 0.0)
    chip6 = launch_distance(world, 6.0, 30.0)
    assert ground6 > ground4 > 0.0
    assert chip6 > ground6
    assert ground6 == pytest.approx(0.677 * 6.0, rel=0.05)  # the fidelity table's roll-out


def test_engine_reads_robot_and_task_from_the_kick():
    """The held-out evaluation takes robot and task from the kick itself, bundled or a file."""
    assert (kick_info("keyframe").robot, kick_info("keyframe").task) == ("naotoe", "straight")
    assert (kick_info("keyframe-nao").robot, kick_info("keyframe-nao").task) == ("nao", "straight")
    info = kick_info("kicklab/kicks/ppo.kick")
    assert (info.robot, info.task) == ("naotoe", "straight")


def test_dropped_ball_settles_alike_at_1_and_8_substeps():
    """A ball dropped 0.15 m rests within 1 s at 1 and 8 substeps, first apexes within 15 mm."""
    (apex1, *_), settled1 = drop_test(1)
    (apex8, *_), settled8 = drop_test(8)
    rest = 0.04027
    assert settled1 < 1.0 and settled8 < 1.0
    assert abs(apex1 - apex8) < 0.015
    e = BallSpec().restitution
    assert np.sqrt((apex8 - rest) / (0.15 - rest)) == pytest.approx(e, abs=0.05)


def test_flying_a_rolling_ball_matches_roll_out():
    """A ball flown alone from rest height at 1 substep ends 0.677 m per m/s (fidelity table)."""
    world = ball_world(1)
    end = fly(world, np.array([0.0, 0.0, 0.04027]), np.array([3.0, 0.0, 0.0]), np.zeros(3), 400)
    world.close()
    assert end == pytest.approx(0.677 * 3.0, rel=0.02)


def test_aim_slope_reads_a_followed_input_as_one():
    """The aim slope: 1 for kicks that follow the input, 0 for a constant kick, nan for one
    desired value."""
    want = np.linspace(-30, 30, 13)
    assert aim_slope(want, want + 2.0) == pytest.approx(1.0)
    assert aim_slope(want, np.full(13, 3.0)) == pytest.approx(0.0)
    assert np.isnan(aim_slope(np.full(3, 5.0), np.arange(3.0)))
