"""Invariants of kick files: same actions as SB3, no pickle, clear refusals, atomic writes."""

from __future__ import annotations

import json
import os
import struct

import numpy as np
import pytest
import torch
from safetensors import safe_open
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from kicklab.env import make_env
from kicklab.episodes import run_episode
from kicklab.errors import KicklabError
from kicklab.kickfile import load_policy_state, policy_state, read_kick_file, save_kick_file
from kicklab.kicks import load_kick
from kicklab.kicks.policy import PolicyKick
from kicklab.layout import LAYOUT_VERSION, ActionMap

META = {"name": "test-kick", "robot": "naotoe", "task": "straight", "action_map": "centered"}


@pytest.fixture(scope="module")
def env():
    """The NAOToe straight kick env."""
    e = make_env("naotoe", "straight")
    yield e
    e.close()


@pytest.fixture(scope="module")
def model(env):
    """An untrained SB3 PPO (64x64 pi and vf) whose weights are shaken so actions differ."""
    m = PPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0, device="cpu",
            policy_kwargs={"net_arch": {"pi": [64, 64], "vf": [64, 64]}})
    gen = torch.Generator().manual_seed(1)
    with torch.no_grad():
        for p in m.policy.parameters():
            p.add_(0.3 * torch.randn(p.shape, generator=gen))
    return m


@pytest.fixture(scope="module")
def observations(env) -> np.ndarray:
    """Real observations of one kick episode under random actions."""
    obs, _ = env.reset(seed=3)
    out, done, rng = [obs], False, np.random.default_rng(0)
    while not done:
        obs, _, done, _, _ = env.step(rng.uniform(-0.3, 0.3, env.action_space.shape))
        out.append(obs)
    return np.array(out)


@pytest.fixture
def kick_path(tmp_path, model):
    """A kick file of ``model`` without normaliser stats."""
    path = tmp_path / "k.kick"
    save_kick_file(path, policy_state(model), META)
    return path


def _stats(size: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(5)
    return rng.normal(0, 0.5, size), rng.uniform(0.01, 4.0, size)


def _ready(kick: PolicyKick, env) -> PolicyKick:
    kick.reset(env.actions)
    return kick


def test_round_trip_acts_like_sb3(kick_path, model, env, observations):
    """A saved and loaded kick gives SB3's deterministic actions on real observations."""
    kick = _ready(PolicyKick.from_file(kick_path), env)
    for obs in observations:
        expected, _ = model.predict(obs, deterministic=True)
        np.testing.assert_allclose(kick.act(obs, 0), expected, atol=1e-6)
    assert np.abs(expected).max() > 0.05  # the comparison is not between zeros


def test_round_trip_with_normaliser_acts_like_sb3(tmp_path, model, env, observations):
    """With normaliser stats, the kick equals SB3 acting on VecNormalize's normalised input."""
    mean, var = _stats(env.observation_space.shape[0])
    path = tmp_path / "n.kick"
    save_kick_file(path, policy_state(model), META, obs_rms=(mean, var))
    kick = _ready(PolicyKick.from_file(path), env)
    norm = VecNormalize(DummyVecEnv([lambda: env]), norm_reward=False)
    norm.obs_rms.mean, norm.obs_rms.var = mean, var
    for obs in observations:
        expected, _ = model.predict(norm.normalize_obs(obs), deterministic=True)
        np.testing.assert_allclose(kick.act(obs, 0), expected, atol=1e-5)


def test_file_holds_no_pickle(kick_path):
    """The file is safetensors: a JSON header with the kicklab metadata, then raw tensors."""
    raw = kick_path.read_bytes()
    (n,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8:8 + n])
    meta = json.loads(header["__metadata__"]["kicklab"])
    assert meta["kind"] == "ppo" and meta["layout_version"] == LAYOUT_VERSION
    assert (meta["obs_size"], meta["action_size"], meta["net_arch"]) == (120, 28, [64, 64])
    with safe_open(str(kick_path), framework="pt") as f:
        assert "action_net.weight" in set(f.keys())


def test_metadata_round_trips(tmp_path, model):
    """Metadata given at save (profile, metrics, numpy numbers) is read back."""
    path = tmp_path / "m.kick"
    meta = {**META, "profile": {"gamma": 0.99}, "metrics": {"reward": np.float32(1.5)},
            "seed": 4, "command": "kicklab train"}
    save_kick_file(path, policy_state(model), meta)
    _, back = read_kick_file(path)
    assert back["profile"] == {"gamma": 0.99} and back["metrics"] == {"reward": 1.5}
    assert back["seed"] == 4 and back["command"] == "kicklab train" and back["created"]


def test_sb3_zip_loads_as_weights_without_trust(tmp_path, model, env, observations):
    """A raw SB3 zip loads without --trust (weights and JSON only), acting like the model."""
    path = tmp_path / "model.zip"
    model.save(path)
    kick = load_kick(str(path), "naotoe")
    kick.reset(env.actions)
    expected, _ = model.predict(observations[0], deterministic=True)
    np.testing.assert_allclose(kick.act(observations[0], 0), expected, atol=1e-6)


def test_sb3_zip_without_weights_refused_without_trust(tmp_path, model):
    """A zip with no policy.pth loads only by unpickling: refused with one line naming --trust."""
    import zipfile

    full, path = tmp_path / "model.zip", tmp_path / "pickled.zip"
    model.save(full)
    with zipfile.ZipFile(full) as src, zipfile.ZipFile(path, "w") as dst:
        for name in src.namelist():
            if name != "policy.pth":
                dst.writestr(name, src.read(name))
    with pytest.raises(KicklabError, match="--trust") as info:
        load_kick(str(path), "naotoe")
    assert "\n" not in str(info.value) and "policy.pth" in str(info.value)


def test_sb3_zip_loads_with_trust(tmp_path, model, env, observations):
    """A trusted SB3 zip loads as a NAOToe kick acting like the model."""
    path = tmp_path / "model.zip"
    model.save(path)
    kick = load_kick(str(path), "naotoe", trust=True)
    assert kick.robot == "naotoe"
    kick.reset(env.actions)
    expected, _ = model.predict(observations[0], deterministic=True)
    np.testing.assert_allclose(kick.act(observations[0], 0), expected, atol=1e-6)


def test_not_a_kick_file(tmp_path):
    """A file that is not a kick file is a clear error."""
    path = tmp_path / "junk.kick"
    path.write_bytes(b"this is not a kick file at all" * 4)
    with pytest.raises(KicklabError, match="not a kicklab kick file"):
        load_kick(str(path))


def test_robot_mismatch(kick_path):
    """A NAOToe kick asked for the NAO is refused naming both robots."""
    with pytest.raises(KicklabError, match="is for robot 'naotoe', not 'nao'"):
        load_kick(str(kick_path), "nao")


def test_layout_mismatch(tmp_path, model):
    """A kick saved with another observation layout is refused."""
    path = tmp_path / "old.kick"
    save_kick_file(path, policy_state(model), {**META, "layout_version": LAYOUT_VERSION + 1})
    with pytest.raises(KicklabError, match="layout"):
        load_kick(str(path), "naotoe")


def test_init_from_other_layout_refused(tmp_path, model):
    """Loading the tensors of a kick of another layout into a model (--init) is refused."""
    path = tmp_path / "old.kick"
    save_kick_file(path, policy_state(model), {**META, "layout_version": LAYOUT_VERSION + 1})
    tensors, meta = read_kick_file(path)
    with pytest.raises(KicklabError, match="layout"):
        load_policy_state(model, tensors, meta)


def test_action_map_mismatch(kick_path, env):
    """reset() refuses an env whose action map differs from the kick's."""
    kick = PolicyKick.from_file(kick_path)
    with pytest.raises(KicklabError, match="action map"):
        kick.reset(ActionMap(env.spec_robot, env.scenario.stand, "linear"))


def test_failed_write_keeps_old_file(kick_path, model, monkeypatch):
    """A write that fails at the rename leaves the old file intact and no temp file."""
    before = kick_path.read_bytes()

    def fail(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(KicklabError, match="No space left"):
        save_kick_file(kick_path, policy_state(model), {**META, "name": "new"})
    assert kick_path.read_bytes() == before
    assert [p.name for p in kick_path.parent.iterdir()] == [kick_path.name]


def test_load_policy_state_round_trip(kick_path, model, env):
    """Loading a kick's tensors into a fresh model reproduces the policy (--init)."""
    fresh = PPO("MlpPolicy", env, n_steps=64, batch_size=64, device="cpu",
                policy_kwargs={"net_arch": [64, 64]})
    tensors, meta = read_kick_file(kick_path)
    load_policy_state(fresh, tensors, meta)
    for key, value in model.policy.state_dict().items():
        assert torch.equal(fresh.policy.state_dict()[key], value), key


def test_load_policy_state_shape_mismatch(kick_path, env):
    """A kick that does not fit the model's network is an error naming its robot and layout."""
    small = PPO("MlpPolicy", env, n_steps=64, batch_size=64, device="cpu",
                policy_kwargs={"net_arch": [16, 16]})
    tensors, meta = read_kick_file(kick_path)
    with pytest.raises(KicklabError, match=r"robot 'naotoe', layout \d+.*does not fit"):
        load_policy_state(small, tensors, meta)


def test_load_kick_plays_an_episode(kick_path, env):
    """load_kick with a .kick path plays a whole episode."""
    kick = load_kick(str(kick_path), "naotoe")
    result = run_episode(env, kick, seed=1)
    assert np.isfinite(result.reward) and np.isfinite(result.distance)
