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
    """Joint limits are SimSpark's (side-dependent for rolls, mirrored between sides)."""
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


def test_mirror_table_follows_simspark_for_the_legs():
    """The leg's pitch, toe and hip yaw-pitch joints mirror with +1, its roll joints with -1
    (SimSpark's rule); the head yaw maps onto itself with -1."""
    m = NAOTOE.mirror
    assert m["rle3"] == ("lle3", 1) and m["lle1"] == ("rle1", 1) and m["rle7"] == ("lle7", 1)
    assert m["lle2"] == ("rle2", -1) and m["rle6"] == ("lle6", -1) and m["he1"] == ("he1", -1)


def test_leg_roll_joints_share_an_axis():
    """As in SimSpark, lle2/rle2 and lle6/rle6 have the same axis, so +10 deg on both hip
    rolls moves both feet the same way, to the robot's left (-x)."""
    assert NAOTOE.joint("lle2").axis == NAOTOE.joint("rle2").axis == (0.0, 1.0, 0.0)
    assert NAOTOE.joint("lle6").axis == NAOTOE.joint("rle6").axis
    c, body, links, joints = _load(NAOTOE)
    before = {f: np.array(c.getLinkState(body, links[f])[0]) for f in ("lfoot", "rfoot")}
    for eff in ("lle2", "rle2"):
        c.resetJointState(body, joints[eff], math.radians(10.0))
    moved = {f: np.array(c.getLinkState(body, links[f])[0]) - before[f] for f in before}
    c.disconnect()
    assert moved["lfoot"][0] == pytest.approx(moved["rfoot"][0], abs=1e-9)
    assert moved["lfoot"][0] < -0.03  # +x is the robot's right


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_pose_and_its_mirror_are_mirror_images(seed):
    """A random pose and its mirror by ``RobotSpec.mirror`` (other side's joint, sign) put
    every link at the mirror image (x negated) of its twin's position."""
    rng = np.random.default_rng(seed)
    q = {j.effector: rng.uniform(max(j.lower, -0.6), min(j.upper, 0.6)) for j in NAOTOE.joints}
    mirrored = {other: sign * q[eff] for eff, (other, sign) in NAOTOE.mirror.items()}
    positions = []
    for pose in (q, mirrored):
        c, body, links, joints = _load(NAOTOE)
        for eff, angle in pose.items():
            c.resetJointState(body, joints[eff], angle)
        positions.append({n: np.array(c.getLinkState(body, i)[0]) for n, i in links.items()})
        c.disconnect()
    twin = {n: ("r" + n[1:] if n[0] == "l" else "l" + n[1:]) if n[0] in "lr" else n
            for n in positions[0]}
    for name, pos in positions[0].items():
        np.testing.assert_allclose(positions[1][twin[name]], pos * [-1, 1, 1], atol=1e-9,
                                   err_msg=name)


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
