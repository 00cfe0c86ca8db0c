"""Invariants of the scripted motions (short runs of kicklab.motions; the 100-run check is
benchmarks/motions.py)."""

import numpy as np
import pytest

from kicklab.gait import leg_ik, stand_pose, step_in_place_table
from kicklab.motions import run_motion
from kicklab.robot import NAOTOE


def test_leg_ik_straight_leg():
    """The IK of the zero-pose ankle position is the zero pose."""
    hip, knee, ankle = leg_ik(0.005, -0.22)
    assert max(abs(hip), abs(knee), abs(ankle)) < 1e-3


def test_stand_pose_keeps_feet_flat():
    """In the stand pose hip + knee + ankle pitch = 0, so the feet are flat."""
    q = stand_pose(NAOTOE)
    idx = {j.effector: i for i, j in enumerate(NAOTOE.joints)}
    for s in "lr":
        assert q[idx[f"{s}le3"]] + q[idx[f"{s}le4"]] + q[idx[f"{s}le5"]] == pytest.approx(0)


def test_step_table_lifts_each_foot():
    """Stepping in place alternates: each knee bends more than standing in some cycle."""
    table = step_in_place_table(NAOTOE)
    idx = {j.effector: i for i, j in enumerate(NAOTOE.joints)}
    stand = stand_pose(NAOTOE)
    for s in "lr":
        assert np.min(table[:, idx[f"{s}le4"]]) < stand[idx[f"{s}le4"]] - 0.05


@pytest.mark.parametrize("robot", ["naotoe", "nao"])
@pytest.mark.parametrize("motion,seconds", [("stand", 20.0), ("step", 10.0)])
def test_motion_does_not_fall(robot, motion, seconds):
    """Standing and stepping in place with beam noise do not fall (3 seeds)."""
    for seed in range(3):
        fell, _ = run_motion(robot, motion, seed, seconds)
        assert not fell
