"""Invariants of the robot specs and the generated URDFs."""

import math

import numpy as np
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient

from kicklab.paths import urdf_path
from kicklab.robot import MAX_SPEED, NAO, NAOTOE, ROBOTS
from kicklab.urdf import inertia, to_urdf

SPECS = [NAO, NAOTOE]


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.name)
def test_total_mass(spec):
    """Both robots weigh 4.6071 kg, as SimSpark's rsg files."""
    assert spec.total_mass == pytest.approx(4.6071, abs=1e-6)


def test_joint_counts_and_names():
    """NAO has 22 hinges, NAOToe 24 (lj7 toes); effector names are SimSpark's."""
    assert len(NAO.joints) == 22 and len(NAOTOE.joints) == 24
    names = [j.effector for j in NAOTOE.joints]
    assert names[:2] == ["he1", "he2"] and "lle7" in names and "rle7" in names
    assert all(j.perceptor == j.effector.replace("e", "j", 1) if j.group != "head"
               else j.perceptor.startswith("hj") for j in NAOTOE.joints)


@pytest.mark.parametrize("eff,lo,hi", [("rle2", -45, 25), ("lle2", -25, 45), ("rle6", -25, 45),
                                       ("lle6", -45, 25), ("rae2", -95, 1), ("lae2", -1, 95),
                                       ("rle4", -130, 1), ("rle7", -1, 70), ("he1", -120, 120)])
def test_limits(eff, lo, hi):
    """Joint limits are SimSpark's (side-dependent for rolls)."""
    j = NAOTOE.joint(eff)
    assert (j.lower_deg, j.upper_deg) == (lo, hi)
    assert j.max_speed == pytest.approx(MAX_SPEED) and MAX_SPEED == pytest.approx(6.1395447)


def test_inertia_matches_spec_table():
    """Box, sphere and capsule inertias equal ODE's dMassSet*Total values."""
    assert inertia(NAOTOE.body("torso")) == pytest.approx((4.30042e-3, 4.30042e-3, 2.02850e-3),
                                                           rel=1e-5)
    assert inertia(NAOTOE.body("neck")) == pytest.approx((4.49833e-5, 4.49833e-5, 5.4e-6),
                                                          rel=1e-4)
    assert inertia(NAOTOE.body("rtoe")) == pytest.approx((2.51862e-6, 1.20242e-5, 1.41728e-5),
                                                          rel=1e-4)


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.name)
def test_urdf_is_generated_from_spec(spec):
    """The bundled URDF is exactly what kicklab.urdf generates from the spec."""
    assert urdf_path(spec.urdf_file).read_text() == to_urdf(spec)


def test_mirror_table():
    """Mirror maps left<->right; pitch joints keep their sign, roll and yaw joints flip."""
    m = NAOTOE.mirror
    assert m["rle3"] == ("lle3", 1) and m["lle2"] == ("rle2", -1) and m["rle6"] == ("lle6", -1)
    assert m["rae2"] == ("lae2", -1) and m["he1"] == ("he1", -1) and m["rle7"] == ("lle7", 1)
    for eff, (other, sign) in m.items():
        a, b = NAOTOE.joint(eff), NAOTOE.joint(other)
        lim = (a.lower_deg, a.upper_deg) if sign > 0 else (-a.upper_deg, -a.lower_deg)
        assert lim == (b.lower_deg, b.upper_deg)


def _load(spec):
    c = BulletClient(connection_mode=pybullet.DIRECT)
    body = c.loadURDF(str(urdf_path(spec.urdf_file)), [0, 0, 0],
                      flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
    links = {c.getJointInfo(body, i)[12].decode(): i for i in range(c.getNumJoints(body))}
    joints = {c.getJointInfo(body, i)[1].decode(): i for i in range(c.getNumJoints(body))}
    return c, body, links, joints


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.name)
def test_zero_pose_soles(spec):
    """In the zero pose the soles are 0.385 m below the torso centre."""
    c, body, links, _ = _load(spec)
    lowest = min(c.getAABB(body, links[n])[0][2] for n in links)
    assert lowest == pytest.approx(-0.385, abs=1e-6)
    c.disconnect()


@pytest.mark.parametrize("eff", [j.effector for j in NAOTOE.joints])
def test_each_joint_moves_its_body(eff):
    """A positive angle rotates the child right-handedly about the spec axis; the parent stays."""
    c, body, links, joints = _load(NAOTOE)
    j = NAOTOE.joint(eff)
    child = links[j.child]
    parent = links.get(j.parent, -1)

    def orn(link):
        return (c.getLinkState(body, link)[1] if link >= 0
                else c.getBasePositionAndOrientation(body)[1])

    c0, p0 = orn(child), orn(parent)
    c.resetJointState(body, joints[eff], 0.2)
    c1, p1 = orn(child), orn(parent)
    assert np.allclose(p0, p1, atol=1e-9)
    diff = c.getDifferenceQuaternion(c0, c1)
    axis, angle = c.getAxisAngleFromQuaternion(diff)
    if angle > math.pi:
        angle, axis = 2 * math.pi - angle, [-a for a in axis]
    assert angle == pytest.approx(0.2, abs=1e-6)
    assert np.allclose(axis, j.axis, atol=1e-6)
    anchor = np.array(c.getLinkState(body, child)[4])
    assert np.allclose(anchor, j.anchor, atol=1e-9)
    c.disconnect()


def test_robot_names():
    """The registry lists naotoe and nao."""
    assert set(ROBOTS) == {"naotoe", "nao"}
