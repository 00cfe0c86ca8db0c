"""Invariants of carrying kicks between worlds (the left leg roll axes of world 1 and 2)."""

from __future__ import annotations

import re

import numpy as np
import pytest
import torch

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.errors import KicklabError
from kicklab.kickfile import read_kick_file
from kicklab.kicks import bundled_kicks, load_kick
from kicklab.kicks.carried import (
    CARRIED,
    CarriedKick,
    carried_columns,
    carry_action,
    carry_weights,
    changed_joints,
    unwrap,
    world_of,
)
from kicklab.kicks.policy import build_actor
from kicklab.layout import obs_fields
from kicklab.robot import WORLD_VERSION, get_robot
from tests.kickfiles import NAO_WORLD1


@pytest.fixture(scope="module")
def env():
    """A NAOToe straight-kick env."""
    e = make_env("naotoe", "straight")
    yield e
    e.close()


def _world1_keyframe(tmp_path) -> str:
    """The bundled keyframe kick written as a world-1 file: lle2 / lle6 negated, no world."""
    text = bundled_kicks()["keyframe"].read_text()
    text = re.sub(r"^world = .*\n", "", text, flags=re.M)

    def negate(m):
        return re.sub(r"angle = (-?[0-9.]+)", lambda a: f"angle = {-float(a.group(1))}",
                      m.group(0))

    text = re.sub(r"joints\.lle[26] = \{[^}]*\}", negate, text)
    path = tmp_path / "old.toml"
    path.write_text(text)
    return str(path)


def test_a_world1_file_plays_as_its_world2_twin(env, tmp_path):
    """The keyframe kick as a world-1 file is carried and acts like the bundled world-2 file:
    the same actions on every cycle and the same episode."""
    old, new = load_kick(_world1_keyframe(tmp_path)), load_kick("keyframe")
    assert isinstance(old, CarriedKick) and not isinstance(new, CarriedKick)
    a, b = run_episode(env, old, 4), run_episode(env, new, 4)
    assert a.distance == pytest.approx(b.distance, abs=1e-6) and a.fell == b.fell
    obs, _ = env.reset(seed=4)
    old.reset(env.actions)
    new.reset(env.actions)
    for cycle in range(12):
        np.testing.assert_allclose(old.act(obs, cycle), new.act(obs, cycle), atol=1e-6)


def test_carrying_an_action_twice_gives_it_back(env):
    """The world change is its own inverse: carrying an action twice returns it (targets
    inside both ranges), and only the carried joints' angle entries change."""
    _, legs = carried_columns("naotoe")
    rng = np.random.default_rng(0)
    for _ in range(20):
        action = rng.uniform(-0.5, 0.5, env.action_space.shape).astype(np.float32)
        once = carry_action(action, env.actions, legs)
        np.testing.assert_allclose(carry_action(once, env.actions, legs), action, atol=1e-6)
        changed = np.flatnonzero(np.abs(once - action) > 1e-9)
        assert set(changed) <= {2 * k for k in legs}


def test_the_carried_columns_are_the_left_rolls_angles_and_rates():
    """The observation columns carried are lle2 / lle6's angles and rates, for both robots."""
    for robot in ("naotoe", "nao"):
        spec = get_robot(robot)
        legs = [j.effector for j in spec.leg_joints]
        cols, picks = carried_columns(robot)
        field = obs_fields(spec)["legs"]
        assert [legs[k] for k in picks] == list(CARRIED)
        assert cols == [field.start + k for k in picks] + \
            [field.start + len(legs) + k for k in picks]


def test_bundled_kicks_from_older_worlds_are_carried_and_say_their_world():
    """A bundled kick file from an older world loads carried over exactly the joints changed
    since; the bundled keyframe kicks are files of this world."""
    from kicklab.mirror import MirroredKick

    for name, path in bundled_kicks().items():
        kick = load_kick(name)
        if isinstance(kick, MirroredKick):  # a mirrored kick file (ppo-left): its source's
            kick = kick.inner
        if path.suffix == ".kick":
            made_in = world_of(read_kick_file(path)[1])
            assert isinstance(kick, CarriedKick) == (made_in < WORLD_VERSION), name
            if made_in < WORLD_VERSION:
                assert kick.joints == changed_joints(made_in) and unwrap(kick) is kick.inner
        else:
            assert not isinstance(kick, CarriedKick), name
    assert WORLD_VERSION == 3


def test_changed_joints_compose_over_the_worlds_between():
    """World 1 -> 3 changes the leg rolls and the arms; 2 -> 3 the arms; the same either way."""
    assert changed_joints(1, 3) == ("lle2", "lle6", "lae2", "lae3", "lae4")
    assert changed_joints(2, 3) == changed_joints(3, 2) == ("lae2", "lae3", "lae4")
    assert changed_joints(3, 3) == ()


def test_arm_joints_are_carried_in_the_observation_only():
    """The left arm's carried columns are its angles and rates in the arm field; no action
    (legs only) changes for them."""
    spec = get_robot("naotoe")
    arms = [j.effector for j in spec.joints if j.group == "arm"]
    field = obs_fields(spec)["arms"]
    cols, picks = carried_columns("naotoe", ("lae2", "lae3", "lae4"))
    ks = [arms.index(e) for e in ("lae2", "lae3", "lae4")]
    assert picks == [] and cols == [field.start + k for k in ks] + \
        [field.start + len(arms) + k for k in ks]


@pytest.mark.parametrize("world", [0, 4, "two", True, 1.5])
def test_a_world_kicklab_does_not_know_is_an_error(world):
    """A kick file's world must be one this kicklab knows."""
    with pytest.raises(KicklabError, match="world"):
        world_of({"name": "k", "world": world})


def test_a_toml_kick_of_an_unknown_world_is_one_line(tmp_path, runner):
    """A TOML kick with world = 7 is a one-line error from the CLI."""
    from kicklab.cli import cli
    from tests.commands.checks import assert_one_line_error

    text = bundled_kicks()["keyframe"].read_text().replace("world = 3", "world = 7")
    (tmp_path / "k.toml").write_text(text)
    result = runner.invoke(cli, ["render", "o.mp4", "--kick", str(tmp_path / "k.toml")])
    assert_one_line_error(result, "world = 7")


def test_carried_weights_start_a_run_where_the_kick_was():
    """A world-1 network re-expressed for this world: its value is the same on the carried
    observation (leg rolls and left arm), every action but the carried angles is the same,
    and those are negated and scaled (exactly so for a weight shift onto the left leg)."""
    tensors, meta = read_kick_file(NAO_WORLD1)
    cols, legs = carried_columns(meta["robot"], changed_joints(1))
    new = carry_weights(tensors, meta["robot"])
    obs = np.random.default_rng(1).normal(size=tensors["obs_rms.mean"].shape[0])
    flipped = obs.copy()
    flipped[cols] = -flipped[cols]

    def outputs(t, o):
        z = (o - t["obs_rms.mean"].numpy()) / np.sqrt(t["obs_rms.var"].numpy() + 1e-8)
        z = torch.as_tensor(np.clip(z, -10, 10), dtype=torch.float32)
        return build_actor(t, meta["activation"])(z).detach().numpy()

    before, after = outputs(tensors, obs), outputs(new, flipped)
    rows = [2 * k for k in legs]
    keep = [i for i in range(len(before)) if i not in rows]
    np.testing.assert_allclose(after[keep], before[keep], atol=1e-5)
    assert all(np.sign(after[r]) == -np.sign(before[r]) for r in rows if abs(before[r]) > 1e-3)
