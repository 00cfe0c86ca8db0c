"""The genetic baseline's genome: keyframes in the unit cube, kick files, starting points."""

from __future__ import annotations

import numpy as np
import pytest

from kicklab.errors import KicklabError
from kicklab.evaluation import KickInfo, Scenario, evaluate
from kicklab.genetic import MAX_CYCLES, MIN_SPEED, Genome, Keyframe, fit_cycles
from kicklab.kicks import bundled_kicks, read_keyframe
from kicklab.robot import get_robot
from kicklab.scenario import KICK_CYCLES


@pytest.mark.parametrize("robot, size", [("naotoe", 116), ("nao", 100)])
def test_genome_size_is_angle_and_speed_per_leg_joint_and_a_duration(robot, size):
    """Each keyframe holds an angle and a speed per leg joint and one duration."""
    g = Genome(robot, 4)
    assert g.size == size == 4 * (2 * len(get_robot(robot).leg_joints) + 1)


def test_every_point_of_the_cube_is_a_valid_kick():
    """Any vector decodes to angles in the joint ranges, speeds in range and durations that
    fit the kick's cycles."""
    g = Genome("naotoe")
    rng = np.random.default_rng(3)
    for x in [np.zeros(g.size), np.ones(g.size), *rng.uniform(-0.5, 1.5, (20, g.size))]:
        frames = g.decode(x)
        assert 4 <= sum(f.cycles for f in frames) <= KICK_CYCLES
        for f in frames:
            assert 1 <= f.cycles <= MAX_CYCLES
            for j, a, s in zip(g.joints, f.angles, f.speeds):
                assert j.lower - 1e-12 <= a <= j.upper + 1e-12
                assert MIN_SPEED - 1e-12 <= s <= j.max_speed + 1e-12


def test_fit_cycles_shortens_the_longest_first():
    """Durations over the kick's cycles lose cycles from the longest keyframe."""
    z = np.zeros(1)
    frames = fit_cycles([Keyframe(c, z, z) for c in (8, 8, 8, 2)], total=18)
    assert [f.cycles for f in frames] == [5, 5, 6, 2]


def test_kick_file_reads_back_to_the_same_vector(tmp_path):
    """A genome written as a keyframe file and read back is the same genome (to the
    file's rounding)."""
    g = Genome("naotoe")
    x = g.encode(g.decode(np.random.default_rng(5).uniform(0, 1, g.size)))
    path = tmp_path / "g.toml"
    path.write_text(g.to_toml(x, made_by="a test"))
    back, notes = g.from_kick(read_keyframe(path), "g.toml")
    assert notes == [] and np.abs(back - x).max() < 1e-4


def test_the_keyframe_kick_as_a_genome_plays_the_same_episode(tmp_path):
    """The bundled keyframe kick and its genome (every joint written out in every
    keyframe) send the ball to the same place."""
    g = Genome("naotoe")
    x, _ = g.from_kick(read_keyframe(bundled_kicks()["keyframe"]), "keyframe")
    path = tmp_path / "k.toml"
    path.write_text(g.to_toml(x))
    scenarios = [Scenario(11), Scenario(12)]
    a = evaluate(KickInfo("keyframe", "naotoe", "straight"), scenarios).results
    b = evaluate(KickInfo(str(path), "naotoe", "straight"), scenarios).results
    for ra, rb in zip(a, b):
        assert np.allclose(ra.ball_end, rb.ball_end, atol=0.02) and ra.fell == rb.fell


def test_a_start_of_more_phases_than_keyframes_is_refused():
    """An init kick of more phases than the genome's keyframes is a one-line error."""
    with pytest.raises(KicklabError, match="keyframes"):
        Genome("naotoe", 3).from_kick(read_keyframe(bundled_kicks()["keyframe"]), "keyframe")


def test_another_robots_start_is_refused():
    """A NAO keyframe kick cannot start a NAOToe search."""
    with pytest.raises(KicklabError, match="nao"):
        Genome("naotoe").from_kick(read_keyframe(bundled_kicks()["keyframe-nao"]),
                                   "keyframe-nao")


def test_the_stand_start_is_the_stand_pose_in_every_keyframe():
    """The search from nothing starts with every keyframe the same pose."""
    g = Genome("naotoe")
    frames = g.decode(g.from_stand())
    assert all(np.allclose(f.angles, frames[0].angles) for f in frames)
