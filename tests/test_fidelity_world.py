"""The robot world against SimSpark's measured rest state, latency and speed clip."""

from __future__ import annotations

import pytest

from kicklab import fidelity


@pytest.fixture(scope="module")
def rest():
    w = fidelity.make_world()
    try:
        yield fidelity.robot_rest(w)
    finally:
        w.close()


def test_rest_torso_height(rest):
    """After a beam and 2 s at zero joint velocity the torso centre is within 2 mm of 0.3839 m."""
    assert abs(rest.torso_z - fidelity.SIMSPARK_TORSO_Z) < 0.002
    assert rest.torso_up_z > 0.9999


@pytest.mark.parametrize("side", ["lf", "rf"])
def test_rest_foot_force(rest, side):
    """Each foot carries SimSpark's 16.5 N at rest within 10%."""
    assert abs(rest.forces[side] - fidelity.SIMSPARK_FOOT_FZ) < 0.10 * fidelity.SIMSPARK_FOOT_FZ


@pytest.mark.parametrize("side", ["lf1", "rf1"])
def test_rest_toe_force(rest, side):
    """Each toe carries SimSpark's 6.1 N at rest within 10%."""
    assert abs(rest.forces[side] - fidelity.SIMSPARK_TOE_FZ) < 0.10 * fidelity.SIMSPARK_TOE_FZ


def test_rest_total_force_and_accelerometer(rest):
    """At rest the FRPs carry the robot's weight (1%) and the accelerometer reads +9.81 up."""
    assert abs(sum(rest.forces.values()) - 45.186) < 0.01 * 45.186
    assert abs(rest.acc[2] - 9.81) < 0.05


@pytest.mark.parametrize("delay, expected", [(1, 2), (0, 1)])
def test_latency(delay, expected):
    """A command after percept k first moves the joint one step in k+2 (delay 1), k+1 (delay 0)."""
    w = fidelity.make_world(command_delay=delay)
    try:
        n, step = fidelity.latency(w)
    finally:
        w.close()
    assert n == expected
    assert abs(step - 1.0) < 0.05


def test_speed_clip():
    """A -10 rad/s command moves the joint at the 6.1395 rad/s limit (within 1%)."""
    w = fidelity.make_world()
    try:
        s = fidelity.speed_clip(w)
    finally:
        w.close()
    assert abs(s - fidelity.SIMSPARK_SPEED_CLIP) < 0.01 * fidelity.SIMSPARK_SPEED_CLIP
