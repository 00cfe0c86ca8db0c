"""Invariants of residual kicks: a zero residual plays the base kick exactly, in the training
env and as a kick file, and the kick file plays without the files it was trained from."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import torch

from kicklab.env import make_env
from kicklab.errors import KicklabError
from kicklab.kickfile import read_kick_file, save_kick_file
from kicklab.kicks import load_kick
from kicklab.kicks.policy import PolicyKick
from kicklab.kicks.residual import ResidualKick, combine, own_tensors, pack_base
from kicklab.profile import Profile
from kicklab.robot import WORLD_VERSION
from kicklab.training import training_env

SEEDS = (3, 4)


def plain_kick_file(folder) -> tuple[dict, dict, object]:
    """(tensors, metadata, path) of a plain trained kick: the bundled ``ppo``'s own network
    (without the base it carries if it is a residual kick), written to ``folder``."""
    from kicklab.kicks import bundled_kicks

    tensors, meta = read_kick_file(bundled_kicks()["ppo"])
    tensors, meta = own_tensors(tensors), {k: v for k, v in meta.items() if k != "base"}
    meta["world"] = WORLD_VERSION  # a kick file of this kicklab (``ppo`` itself is carried)
    stats = (tensors["obs_rms.mean"].numpy(), tensors["obs_rms.var"].numpy())
    own = {k: v for k, v in tensors.items() if not k.startswith("obs_rms")}
    path = folder / "plain.kick"
    save_kick_file(path, own, meta, stats)
    return tensors, meta, path


@pytest.fixture(scope="module")
def plain(tmp_path_factory):
    """A plain trained kick file: (tensors, metadata, path)."""
    return plain_kick_file(tmp_path_factory.mktemp("plain"))


@pytest.fixture(scope="module")
def ppo_file(plain):
    """A plain trained kick's (tensors, metadata)."""
    return plain[:2]


def _zero_policy(tensors: dict, meta: dict) -> PolicyKick:
    own = {k: v.clone() for k, v in tensors.items()}
    own["action_net.weight"].zero_()
    own["action_net.bias"].zero_()
    return PolicyKick(own, meta)


def _episode(env, kick, seed: int, residual: bool) -> dict:
    """Play one episode: ``kick`` itself, or zero actions through a ResidualEnv on it."""
    obs, _ = env.reset(seed=seed)
    kick.reset(env.actions)
    done, cycle, info = False, 0, {}
    while not done:
        action = np.zeros(env.action_space.shape, np.float32) if residual else kick.act(obs, cycle)
        obs, _, done, _, info = env.step(action)
        cycle += 1
    return info


def test_combine_clips_the_residual_and_the_sum():
    """The env action is clip(base + clip(residual)), in float32."""
    out = combine(np.array([0.9, 0.0, 0.5]), np.array([0.5, 3.0, -0.2]))
    assert out.dtype == np.float32
    assert np.allclose(out, [1.0, 1.0, 0.3])


def test_zero_actions_in_a_residual_env_play_the_base_kick():
    """With zero residual actions, a ResidualEnv's episode is the base kick's own episode."""
    plain = make_env("naotoe", "straight")
    wrapped = training_env({"robot": "naotoe", "task": "straight"}, base_kick="keyframe")
    try:
        kick = load_kick("keyframe")
        for seed in SEEDS:
            a, b = _episode(plain, kick, seed, False), _episode(wrapped, kick, seed, True)
            assert a["distance"] == b["distance"] and a["fell"] == b["fell"]
    finally:
        plain.close()
        wrapped.close()


def test_zero_policy_residual_kick_acts_as_its_base(ppo_file):
    """A residual kick whose policy outputs zero acts exactly as its base kick."""
    env = make_env("naotoe", "straight")
    try:
        base = load_kick("keyframe")
        kick = ResidualKick(load_kick("keyframe"), _zero_policy(*ppo_file))
        obs, _ = env.reset(seed=SEEDS[0])
        base.reset(env.actions)
        kick.reset(env.actions)
        for cycle in range(3):
            assert np.array_equal(kick.act(obs, cycle), base.act(obs, cycle).astype(np.float32))
    finally:
        env.close()


def _residual_file(path, tensors: dict, meta: dict, base) -> None:
    """Write a residual kick file on the kick file ``base`` (its action layer halved)."""
    extra, spec = pack_base(base)
    own = {k: v for k, v in tensors.items() if not k.startswith("obs_rms")}
    own = {k: v * 0.5 if k.startswith("action_net") else v for k, v in own.items()}
    stats = (tensors["obs_rms.mean"].numpy(), tensors["obs_rms.var"].numpy())
    save_kick_file(path, own, {**meta, "name": path.stem, "base": spec}, stats, extra)


def _played_without(path, folder, seed: int):
    """Load the kick file ``path``, note its first 3 actions, delete ``folder``, and load it
    again: (the kick loaded again, an observation, the actions it gave before)."""
    env = make_env("naotoe", "straight")
    try:
        obs, _ = env.reset(seed=seed)
        before = load_kick(str(path))
        before.reset(env.actions)
        expected = [before.act(obs, c) for c in range(3)]
        shutil.rmtree(folder)
        after = load_kick(str(path))
        after.reset(env.actions)
        return after, obs, expected
    finally:
        env.close()


def _same_actions(kick, obs, expected) -> bool:
    """Whether ``kick`` gives the ``expected`` actions for ``obs`` on cycles 0, 1, 2."""
    return all(np.array_equal(kick.act(obs, c), expected[c]) for c in range(3))


def test_kick_file_carries_its_base(ppo_file, tmp_path):
    """A residual kick file on a reach kick plays the same without the reach file or its
    trained base kick on disk."""
    folder = tmp_path / "src"
    folder.mkdir()
    path = tmp_path / "res.kick"
    _residual_file(path, *ppo_file, _reach(folder))
    after, obs, expected = _played_without(path, folder, SEEDS[1])
    assert isinstance(after, ResidualKick) and _same_actions(after, obs, expected)
    assert not np.array_equal(expected[0], after.base.act(obs, 0))  # the policy adds


def test_nested_bases_play_without_their_files(ppo_file, tmp_path):
    """A residual kick on a reach kick on a residual kick (on a reach kick on a trained kick)
    acts the same after every file it was built from is gone."""
    folder = tmp_path / "src"
    folder.mkdir()
    _residual_file(folder / "inner.kick", *ppo_file, _reach(folder))
    outer_reach = folder / "outer.toml"
    outer_reach.write_text('name = "o"\nworld = 3\nbase = "inner.kick"\nreach_ref = 0.2\n'
                           'reach_span = 0.05\n[gain]\nrle3 = 0.05\n')
    path = tmp_path / "outer.kick"
    _residual_file(path, *ppo_file, outer_reach)
    after, obs, expected = _played_without(path, folder, SEEDS[0])
    assert after.base.name == "o" and isinstance(after.base.base, ResidualKick)
    assert after.base.base.base.name == "r"
    assert _same_actions(after, obs, expected)


def test_a_damaged_base_is_a_one_line_error(ppo_file, tmp_path):
    """A kick file whose base entry is unreadable is refused with a KicklabError naming it."""
    tensors, meta = ppo_file
    own = {k: v for k, v in tensors.items() if not k.startswith("obs_rms")}
    path = tmp_path / "bad.kick"
    save_kick_file(path, own, {**meta, "base": {"kind": "spline"}})
    with pytest.raises(KicklabError, match="bad.kick.*base"):
        load_kick(str(path))


def test_a_residual_kick_packs_to_the_base_it_carries(ppo_file, tmp_path):
    """pack_base of a residual kick file gives back the base stored in it, tensors and spec."""
    tensors, meta = ppo_file
    own = {k: v for k, v in tensors.items() if not k.startswith("obs_rms")}
    extra, spec = pack_base(_reach(tmp_path))
    path = tmp_path / "r.kick"
    save_kick_file(path, own, {**meta, "base": spec}, None, extra)
    again, spec2 = pack_base(path)
    assert spec2 == spec and set(again) == set(extra)
    assert all(torch.equal(again[k], extra[k]) for k in extra)


def _reach(folder) -> object:
    shutil.copy(plain_kick_file(folder)[2], folder / "base.kick")
    path = folder / "reach.toml"
    path.write_text('name = "r"\nworld = 3\nbase = "base.kick"\nreach_ref = 0.2\n'
                    'reach_span = 0.05\n[gain]\nrle4 = 0.1\n')
    return path


def test_a_residual_profile_needs_an_init_kick():
    """residual = true without an init kick is a profile error."""
    with pytest.raises(KicklabError, match="residual needs an init kick"):
        Profile(residual=True)
    assert Profile(residual=True, init="keyframe").base_kick == "keyframe"


def test_zero_action_layer_makes_the_mean_action_zero():
    """After zero_action_layer, the policy's deterministic action is 0 for any observation
    and its std is the one given."""
    from kicklab.training import build_model
    from kicklab.warmstart import zero_action_layer

    env = make_env("naotoe", "straight")
    try:
        model = build_model(Profile(envs=2, n_steps=8, nminibatches=1), env.observation_space,
                            env.action_space, 0)
        zero_action_layer(model, 0.005)
        obs = torch.randn(5, env.observation_space.shape[0])
        with torch.no_grad():
            dist = model.policy.get_distribution(obs).distribution
        assert torch.count_nonzero(dist.mean) == 0
        assert torch.allclose(dist.stddev, torch.full_like(dist.stddev, 0.005))
    finally:
        env.close()
