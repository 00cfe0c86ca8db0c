"""Mirroring (kicklab.mirror): the maps, the mirrored world, mirrored kicks and kick files.

Measured on 2026-12-23 (world 3, two physics substeps): the mirrored world is the mirror
image of the right one almost bit for bit.  Over held-out seeds 900,000,000..+9 the left
episode of the mirrored kick and the right episode of the kick differ by at most 4.3e-5 in
any observation value of the 18 learning cycles (ppo; keyframe 7.5e-9, keyframe-reach
6e-8) and by at most 1.1e-7 m in the ball end, y negated (ppo; keyframe 2.7e-11 m).  The
SimSpark recordings M7a (right kick) and M8a (its mirror) end with the ball at y = +-0.04967
m, 1e-6 m apart; kicklab's replays of the two end 2e-12 m apart.
"""

from __future__ import annotations

import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from kicklab.env import make_env
from kicklab.errors import KicklabError
from kicklab.evaluation import EngineSettings, Scenario, evaluate, kick_info
from kicklab.gait import stand_pose, step_in_place_table
from kicklab.kickfile import read_kick_file
from kicklab.kicks import bundled_kicks, load_kick
from kicklab.kicks.carried import world_of
from kicklab.kicks.mirrored import write_mirror
from kicklab.layout import ACTION_MAPS, ActionMap
from kicklab.mirror import (
    MirroredKick,
    action_mirror,
    check_mirror_table,
    decoded_mirror,
    kick_leg,
    mirror_pose,
    mirrored,
    obs_mirror,
    pose_mirror,
)
from kicklab.replay import compare, read_commands, read_run, replay_log
from kicklab.robot import NAOTOE, ROBOTS, get_robot
from kicklab.scenario import ScenarioParams

REPLAYS = Path(__file__).resolve().parent / "data" / "simspark"
SEEDS = range(900_000_000, 900_000_003)
#: the left episode's observations (18 learning cycles) against the right one's, mirrored:
#: measured at most 4.3e-5 (ppo, 10 seeds), 7.5e-9 (keyframe)
OBS_TOLERANCE = 1e-3
#: the left ball end against the right one with y negated, m: measured at most 1.1e-7
END_TOLERANCE = 1e-5


def _episode(env, kick, seed: int) -> tuple[np.ndarray, dict]:
    """The observations of one episode (first and after each step) and the last info."""
    obs, _ = env.reset(seed=seed)
    kick.reset(env.actions)
    rows, cycle, done = [obs], 0, False
    while not done:
        obs, _, done, _, info = env.step(kick.act(obs, cycle))
        rows.append(obs)
        cycle += 1
    return np.array(rows), info


@pytest.fixture(scope="module")
def envs():
    """A right-leg and a left-leg NAOToe straight env."""
    right, left = make_env("naotoe", "straight"), make_env("naotoe", "straight", leg="left")
    yield right, left
    right.close()
    left.close()


# --- the maps --------------------------------------------------------------------------------
@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_every_map_is_its_own_inverse(robot):
    """The pose, observation and action mirrors applied twice give the vector back."""
    spec = get_robot(robot)
    rng = np.random.default_rng(0)
    for m in (pose_mirror(spec), obs_mirror(spec), action_mirror(spec)):
        assert m.is_involution()
        v = rng.normal(size=len(m.index))
        np.testing.assert_array_equal(m.apply(m.apply(v)), v)


def test_the_observation_mirror_swaps_sides_and_negates_lateral_values():
    """Spot checks of the derived observation map: a left leg angle moves to the right leg
    with its table sign, the ball's x (lateral), the gyro's y/z, direction and ball angle
    negate, the counter and distance stay."""
    from kicklab.layout import obs_fields

    spec, fields = NAOTOE, obs_fields(NAOTOE)
    m = obs_mirror(spec)
    legs = [j.effector for j in spec.joints if j.group == "leg"]
    for eff in ("lle2", "lle3", "rle6", "rle1"):
        other, sign = spec.mirror[eff]
        src, dst = (fields["legs"].start + legs.index(e) for e in (eff, other))
        assert m.index[dst] == src and m.sign[dst] == sign
    ball, gyro = fields["ball"].start, fields["gyro"].start
    assert list(m.sign[ball:ball + 3]) == [-1, 1, 1]
    assert list(m.sign[gyro:gyro + 3]) == [1, -1, -1]
    for name, sign in (("direction", -1), ("ball_angle", -1), ("counter", 1), ("distance", 1)):
        assert m.sign[fields[name].start] == sign and m.index[fields[name].start] == \
            fields[name].start


def test_a_symmetric_pose_mirrors_to_itself_and_the_gait_to_its_other_half():
    """The stand pose is its own mirror image; stepping-in-place row k mirrors to row
    k + half a period (the other foot lifted, the sway the other way)."""
    for spec in ROBOTS.values():
        stand = stand_pose(spec)
        np.testing.assert_allclose(mirror_pose(spec, stand), stand, atol=1e-12)
        table = step_in_place_table(spec)
        half = len(table) // 2
        np.testing.assert_allclose(mirror_pose(spec, table), np.roll(table, -half, axis=0),
                                   atol=1e-12)


@pytest.mark.parametrize("mode", ACTION_MAPS)
def test_the_action_mirror_mirrors_the_joint_targets(mode):
    """Negating and swapping action entries asks for the mirrored targets and speeds: the
    same as decoding, mirroring the angles and encoding (either action map)."""
    spec = NAOTOE
    actions = ActionMap(spec, stand_pose(spec), mode)
    rng = np.random.default_rng(1)
    for a in rng.uniform(-1, 1, size=(20, actions.size)):
        np.testing.assert_allclose(action_mirror(spec).apply(a),
                                   decoded_mirror(spec, actions, a), atol=1e-5)


def test_a_robot_without_a_mirror_table_cannot_be_mirrored():
    """A spec with no (or a one-sided) mirror table is a KicklabError naming the robot."""
    with pytest.raises(KicklabError, match="no mirror table entry"):
        check_mirror_table(replace(NAOTOE, mirror={}))
    broken = dict(NAOTOE.mirror, lle2=("rle3", -1))
    with pytest.raises(KicklabError, match="does not map back"):
        check_mirror_table(replace(NAOTOE, mirror=broken))


def test_the_leg_is_checked(tmp_path):
    """An unknown leg is refused by the scenario, the env and a keyframe file."""
    with pytest.raises(ValueError, match="leg"):
        ScenarioParams(leg="middle")
    with pytest.raises(KicklabError, match="unknown leg"):
        make_env("naotoe", "straight", leg="middle")
    path = tmp_path / "k.toml"
    path.write_text('leg = "middle"\n' + bundled_kicks()["keyframe"].read_text())
    with pytest.raises(KicklabError, match="leg: 'middle'"):
        load_kick(str(path))


# --- kicks -----------------------------------------------------------------------------------
def test_mirroring_a_kick_twice_gives_its_actions(envs):
    """The mirror of the mirror of ppo acts exactly as ppo on a real episode's observations;
    ``mirrored`` of a mirrored kick is the kick itself."""
    right, _ = envs
    kick = load_kick("ppo")
    twice = MirroredKick(MirroredKick(kick))
    assert mirrored(mirrored(kick)) is kick and kick_leg(twice) == "right"
    observations, _ = _episode(right, kick, SEEDS[0])
    kick.reset(right.actions)
    twice.reset(right.actions)
    for cycle, obs in enumerate(observations[:-1]):
        np.testing.assert_array_equal(twice.act(obs, cycle), kick.act(obs, cycle))


@pytest.mark.parametrize("ref", ["keyframe", "ppo"])
def test_the_mirrored_kick_plays_the_mirror_image_episode(envs, ref):
    """Same seed, right kick in the right world and its mirror in the left world: every
    learning-cycle observation of the left episode is the mirror of the right one's, the
    ball end is the right one's with y negated, the falls agree (tolerances: module doc)."""
    right, left = envs
    kick = load_kick(ref)
    for seed in SEEDS:
        a, info_a = _episode(right, kick, seed)
        b, info_b = _episode(left, MirroredKick(kick), seed)
        assert len(a) == len(b)
        m = obs_mirror(NAOTOE)
        assert np.abs(m.apply(a[:-1]) - b[:-1]).max() < OBS_TOLERANCE
        end_a, end_b = info_a["ball_end"], info_b["ball_end"]
        np.testing.assert_allclose(end_b, (end_a[0], -end_a[1]), atol=END_TOLERANCE)
        assert info_a["fell"] == info_b["fell"]


def test_the_left_walk_in_is_the_mirror_image(envs):
    """The left scenario starts at the right one's start with y negated and triggers on the
    same cycle, on the left foot."""
    right, left = envs
    right.reset(seed=SEEDS[1])
    left.reset(seed=SEEDS[1])
    r, s = right.scenario, left.scenario
    np.testing.assert_allclose(s.start_offset, r.start_offset * (1, -1))
    assert s.trigger_cycle == r.trigger_cycle and s.kick_sensors[0].startswith("l")


def test_the_engine_plays_a_left_kick_in_the_left_world():
    """kick_info reads the bundled ppo-left's leg; the engine's episode is the mirror of
    ppo's on the same seed."""
    info = kick_info("ppo-left")
    assert info.leg == "left" and kick_info("ppo").leg == "right"
    settings = EngineSettings(workers=1)
    left = evaluate(info, [Scenario(SEEDS[2])], settings).results[0]
    right = evaluate(kick_info("ppo"), [Scenario(SEEDS[2])], settings).results[0]
    np.testing.assert_allclose(left.ball_end, right.ball_end * (1, -1), atol=END_TOLERANCE)


# --- kick files ------------------------------------------------------------------------------
def test_a_mirrored_keyframe_file_mirrors_back_to_the_original(tmp_path):
    """keyframe -> left TOML (leg = "left", joints swapped) -> right TOML: the original's
    phases exactly."""
    left, back = tmp_path / "left.toml", tmp_path / "back.toml"
    write_mirror("keyframe", left, None, "test")
    write_mirror(str(left), back, None, "test")
    mirror = load_kick(str(left))
    assert kick_leg(mirror) == "left" and kick_leg(load_kick(str(back))) == "right"
    original = tomllib.loads(bundled_kicks()["keyframe"].read_text())["phase"]
    assert tomllib.loads(back.read_text())["phase"] == original
    first = tomllib.loads(left.read_text())["phase"][0]["joints"]
    assert first["lle6"]["angle"] == -original[0]["joints"]["rle6"]["angle"]


def test_a_mirrored_kick_file_carries_its_source_and_mirrors_back(tmp_path):
    """ppo -> ppo-left.kick (the source's tensors, a mirror entry, leg left) -> back: the
    same tensors and metadata as ppo.kick (name aside)."""
    left, back = tmp_path / "l.kick", tmp_path / "r.kick"
    write_mirror("ppo", left, None, "test")
    t0, m0 = read_kick_file(bundled_kicks()["ppo"])
    write_mirror(str(left), back, m0["name"], "test")
    assert isinstance(load_kick(str(left)), MirroredKick)
    t1, m1 = read_kick_file(left)
    t2, m2 = read_kick_file(back)
    assert m1["leg"] == "left" and m1["mirror"]["of"] == m0["name"] and m1["name"] == "l"
    for tensors in (t1, t2):
        assert sorted(tensors) == sorted(t0)
        assert all(torch.equal(tensors[k], t0[k]) for k in t0)
    assert world_of(m2) == world_of(m0)
    assert {k: v for k, v in m2.items() if k != "world"} == \
        {k: v for k, v in m0.items() if k != "world"}


# --- SimSpark's mirrored recordings ----------------------------------------------------------
def test_the_spec_mirror_turns_the_recorded_right_kick_into_the_left_one():
    """M7a's commands mirrored with the spec's table are M8a's, value for value; replayed,
    the two end with mirror-image balls (as in the server: 1e-6 m)."""
    right = read_commands(REPLAYS / "M7a_commands.csv")
    left = read_commands(REPLAYS / "M8a_commands.csv")
    np.testing.assert_array_equal(pose_mirror(NAOTOE).apply(right.velocities), left.velocities)
    ends = []
    for name in ("M7a", "M8a"):
        sim, real = replay_log(REPLAYS / f"{name}_commands.csv", REPLAYS / f"{name}_run.csv")
        ends.append(compare(sim, real).ball_end)
    (sim_r, real_r), (sim_l, real_l) = ends
    np.testing.assert_allclose(sim_l, (sim_r[0], -sim_r[1]), atol=1e-6)
    np.testing.assert_allclose(real_l, (real_r[0], -real_r[1]), atol=1e-5)
    assert read_run(REPLAYS / "M8a_run.csv").motion_rows == len(left)
