"""Invariants of the SimSpark-style agent interface."""

import pytest

from kicklab.errors import KicklabError
from kicklab.simspark import SimSparkSession


@pytest.fixture()
def session():
    s = SimSparkSession("naotoe")
    s.beam(-1.0, 0, 0)  # the ball lies at the centre
    for _ in range(100):  # land and settle
        s.step()
    yield s
    s.close()


def test_percept_units_and_names(session):
    """Percepts are keyed by perceptor name, angles in degrees, FRP only in contact."""
    msg = session.step()
    assert set(msg["HJ"]) >= {"hj1", "rlj7", "llj7", "raj1"}
    assert set(msg["FRP"]) == {"lf", "rf", "lf1", "rf1"}
    assert msg["ACC"]["torso"][2] == pytest.approx(9.81, abs=0.05)


def test_command_shows_in_second_percept(session):
    """A command answering percept k changes nothing in k+1 and shows in k+2."""
    before = session.step()["HJ"]["raj1"]
    k1 = session.step({"rae1": 2.0})["HJ"]["raj1"]
    k2 = session.step()["HJ"]["raj1"]
    assert k1 == pytest.approx(before, abs=1e-3)
    assert k2 - before == pytest.approx(2.0 * 0.02 * 57.2958, rel=0.1)


def test_velocity_persists(session):
    """A velocity command keeps acting in later cycles until changed."""
    session.step({"lle4": -1.0})
    a = [session.step()["HJ"]["llj4"] for _ in range(4)]
    steps = [a[i + 1] - a[i] for i in range(3)]
    assert all(s == pytest.approx(-1.0 * 0.02 * 57.2958, rel=0.15) for s in steps)


def test_unknown_effector(session):
    """An unknown effector name is an error listing the valid ones."""
    with pytest.raises(KicklabError, match="rle4"):
        session.step({"xyz": 1.0})
