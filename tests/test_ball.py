"""The ball against SimSpark's measured roll-out, bounce and kicklab's roll-out law."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kicklab import fidelity
from kicklab.ball import (
    BallSpec,
    is_rolling_on_ground,
    predict_rest_offset,
    roll_time_constant,
    rolling_velocity,
    solve_landing,
)
from kicklab.world import CYCLE


@pytest.fixture(scope="module")
def world():
    w = fidelity.make_world()
    yield w
    w.close()


@pytest.mark.parametrize("v0", [2, 5])
def test_rollout_matches_simspark_at_8s(world, v0):
    """A ball given v0 on the ground travels SimSpark's 8 s distance within 2%."""
    got = fidelity.ball_rollout(world, v0, times=(8,))[8]
    ref = fidelity.SIMSPARK_ROLL[v0][3]
    assert abs(got - ref) / ref < 0.02


@pytest.mark.parametrize("v0", [1.0, 3.0, 8.0])
def test_prediction_matches_simulation(world, v0):
    """predict_rest_offset from a rolling ball's velocity gives its 8 s position within 2%."""
    x0, y0 = fidelity.BALL_LANE
    spec = world.physics.ball
    world.place_ball(x0, y0, spec.rest_height, velocity=(v0, 0.3 * v0, 0.0))
    for _ in range(3):
        world.cycle()
    pos, vel, ang = world.ball_state()
    assert is_rolling_on_ground(pos, vel, ang, spec.radius)
    predicted = pos[:2] + predict_rest_offset(vel[:2], 8.0, spec)
    for _ in range(round(8.0 / CYCLE)):
        world.cycle()
    actual = world.ball_state()[0][:2]
    travelled = np.linalg.norm(actual - pos[:2])
    assert np.linalg.norm(predicted - actual) < 0.02 * travelled


def test_rolling_velocity_predicts_roll_after_slip(world):
    """A ball given 4 m/s without spin rolls at v0/1.4 less one cycle's drag (0.5%)."""
    x0, y0 = fidelity.BALL_LANE
    spec = world.physics.ball
    world.place_ball(x0, y0, spec.rest_height, velocity=(4.0, 0.0, 0.0))
    drag = 1 - CYCLE * spec.linear_drag / spec.mass
    expected = rolling_velocity([4.0, 0.0, 0.0], [0.0, 0.0, 0.0]) * drag
    world.cycle()
    pos, v, w = world.ball_state()
    assert is_rolling_on_ground(pos, v, w, spec.radius)
    assert abs(v[0] - expected[0]) < 0.005 * expected[0]


def test_time_constant_close_to_simspark():
    """The roll's time constant at one substep is within 1% of SimSpark's 0.9415 s."""
    assert abs(roll_time_constant(BallSpec()) - 0.9415) < 0.01 * 0.9415


def test_not_rolling_when_airborne_or_sliding():
    """is_rolling_on_ground rejects a lifted, a falling and a sliding ball."""
    r, z = 0.042, BallSpec().rest_height
    rolling_w = [0.0, 2.0 / r, 0.0]
    assert is_rolling_on_ground([0, 0, z], [2.0, 0, 0], rolling_w, r)
    assert not is_rolling_on_ground([0, 0, z + 0.01], [2.0, 0, 0], rolling_w, r)
    assert not is_rolling_on_ground([0, 0, z], [2.0, 0, -0.5], rolling_w, r)
    assert not is_rolling_on_ground([0, 0, z], [2.0, 0, 0], [0, 0, 0], r)


def test_bounces_above_threshold(world):
    """A ball hitting the ground at 3 m/s or 1.5 m/s bounces back with the set restitution."""
    e = BallSpec().restitution
    assert fidelity.ball_bounce(world, 3.0) == pytest.approx(e, abs=0.01)
    assert fidelity.ball_bounce(world, 1.5) == pytest.approx(e, abs=0.01)


def test_landing_conserves_the_rebound():
    """solve_landing: rebound e x the impact speed, the ball above ground and rolling after."""
    spec = BallSpec()
    z0 = spec.rest_height + 0.01
    landing = solve_landing((0.0, 0.0, z0), (1.0, 0.0, -2.0), (0.0, 0.0, 0.0), 0.02, spec)
    v_in = math.sqrt(2.0 ** 2 + 2 * 9.81 * 0.01)
    assert landing.impact_speed == pytest.approx(v_in)
    rest = 0.02 - landing.impact_time
    assert landing.velocity[2] + 9.81 * rest == pytest.approx(spec.restitution * v_in)
    assert landing.position[2] > spec.rest_height
    r = spec.radius
    slip = landing.velocity[0] - r * landing.spin[1]
    assert abs(slip) < 1e-12 and landing.velocity[0] == pytest.approx(1.0 / 1.4)


def test_slow_landing_stays_down_and_high_ball_flies_on():
    """solve_landing: a 0.5 m/s landing ends on the ground; a ball 10 cm up does not land."""
    spec = BallSpec()
    slow = solve_landing((0.0, 0.0, spec.rest_height + 0.001), (0.0, 0.0, -0.5), (0, 0, 0),
                         0.02, spec)
    assert slow.position[2] == spec.rest_height and slow.velocity[2] == 0.0
    assert solve_landing((0.0, 0.0, 0.14), (0.0, 0.0, -1.0), (0, 0, 0), 0.02, spec) is None


def test_no_bounce_below_threshold(world):
    """A ball hitting the ground at 0.5 m/s (under the 0.8 m/s threshold) does not bounce."""
    assert fidelity.ball_bounce(world, 0.5) < 0.05


def test_rest_height(world):
    """The ball comes to rest with its centre at SimSpark's z = 0.04027 (within 0.2 mm)."""
    assert abs(fidelity.ball_rest_height(world) - fidelity.SIMSPARK_BALL_REST_Z) < 2e-4
