"""Invariants of the SimSpark hinge effector model."""

import numpy as np

from kicklab.motors import HingeMotors, angle_controller
from kicklab.robot import MAX_SPEED, NAOTOE


def test_command_is_clamped_and_persists():
    """A command is clamped to the max speed and stays until the next one."""
    m = HingeMotors(NAOTOE, command_delay=0)
    n = len(NAOTOE.joints)
    m.command(np.full(n, -10.0))
    assert np.allclose(m.realize(np.zeros(n)), -MAX_SPEED)
    assert np.allclose(m.realize(np.zeros(n)), -MAX_SPEED)


def test_command_delay_one_cycle():
    """With delay 1 a command is realized one cycle later than with delay 0."""
    m = HingeMotors(NAOTOE, command_delay=1)
    n = len(NAOTOE.joints)
    m.command(np.full(n, 1.0))
    assert np.allclose(m.realize(np.zeros(n)), 0.0)
    assert np.allclose(m.realize(np.zeros(n)), 1.0)


def test_joint_at_limit_keeps_previous_velocity():
    """A joint outside its open range ignores new commands (SimSpark's rule)."""
    m = HingeMotors(NAOTOE, command_delay=0)
    n = len(NAOTOE.joints)
    m.command(np.full(n, 1.0))
    m.realize(np.zeros(n))
    angles = np.zeros(n)
    angles[0] = NAOTOE.joints[0].upper
    m.command(np.full(n, -1.0))
    v = m.realize(angles)
    assert v[0] == 1.0 and v[1] == -1.0


def test_controller_reaches_and_limits():
    """The angle controller aims at the target within the max speed, net of in-flight motion."""
    v = angle_controller(np.array([1.0, 0.01]), np.array([2.0, 2.0]), np.zeros(2),
                         np.array([0.0, 0.5]), 0.02)
    assert v[0] == 2.0 and v[1] == (0.01 - 0.5 * 0.02) / 0.02
