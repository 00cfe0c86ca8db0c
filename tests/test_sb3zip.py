"""Invariants of SB3 .zip kicks: read as weights (never unpickled), written so SB3 loads them."""

from __future__ import annotations

import io
import zipfile

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO

from kicklab.env import make_env
from kicklab.errors import KicklabError
from kicklab.kickfile import read_kick_file
from kicklab.kicks import bundled_kicks, load_kick
from kicklab.kicks.policy import PolicyKick
from kicklab.kicks.residual import own_tensors
from kicklab.sb3zip import write_sb3_zip
from tests.kickfiles import NAO_WORLD1


class _Spaces(gym.Env):
    """An env with given observation and action sizes (for building an SB3 model only)."""

    def __init__(self, obs: int, act: int) -> None:
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (obs,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (act,), np.float32)


class Opaque:
    """A class torch's weights-only loader refuses."""


@pytest.fixture(scope="module")
def env():
    """The NAOToe straight kick env."""
    e = make_env("naotoe", "straight")
    yield e
    e.close()


@pytest.fixture(scope="module")
def observations(env) -> np.ndarray:
    """Observations of one kick episode under small random actions."""
    obs, _ = env.reset(seed=2)
    out, done, rng = [obs], False, np.random.default_rng(1)
    while not done and len(out) < 8:
        obs, _, done, _, _ = env.step(rng.uniform(-0.2, 0.2, env.action_space.shape))
        out.append(obs)
    return np.array(out)


def _sb3(tmp_path, obs: int, act: int, name: str = "m.zip", **kwargs):
    model = PPO("MlpPolicy", _Spaces(obs, act), n_steps=64, batch_size=64, device="cpu",
                seed=0, **kwargs)
    path = tmp_path / name
    model.save(path)
    return model, path


def test_exported_kick_plays_like_its_kick_file(tmp_path, env, observations):
    """A kicklab-written zip of a residual kick with normaliser loads without trust and acts as
    the .kick it came from."""
    out = tmp_path / "ppo.zip"
    write_sb3_zip(bundled_kicks()["ppo"], out)
    kick, back = load_kick("ppo", "naotoe"), load_kick(str(out), "naotoe")
    kick.reset(env.actions)
    back.reset(env.actions)
    for obs in observations:
        np.testing.assert_array_equal(back.act(obs, 0), kick.act(obs, 0))
    assert back.meta["base"] == kick.meta["base"]


def test_exported_zip_loads_in_sb3(tmp_path, observations):
    """stable_baselines3.PPO.load reads an exported zip: the same policy tensors, and predict
    on normalised observations gives the kick's action."""
    source = NAO_WORLD1
    out = tmp_path / "nao.zip"
    write_sb3_zip(source, out)
    model = PPO.load(out, device="cpu")
    tensors, meta = read_kick_file(source)
    policy = PolicyKick(own_tensors(tensors), meta)  # as the file plays it, world aside
    policy._ready = True
    for key, value in model.policy.state_dict().items():
        assert torch.equal(value, tensors[key]), key
    nao_env = make_env("nao", "straight")
    try:
        obs, _ = nao_env.reset(seed=4)
    finally:
        nao_env.close()
    expected, _ = model.predict(policy.normalise(obs), deterministic=True)
    np.testing.assert_allclose(policy.act(obs, 0), expected, atol=1e-6)


def test_sb3_saved_model_loads_without_trust(tmp_path, env, observations):
    """A PPO saved by SB3's model.save() with Table I/II sizes loads without trust and acts
    like model.predict."""
    model, path = _sb3(tmp_path, 120, 28, policy_kwargs={"net_arch": [32, 32],
                                                         "activation_fn": torch.nn.ReLU})
    kick = load_kick(str(path), "naotoe")
    assert kick.meta["activation"] == "relu" and kick.meta["net_arch"] == [32, 32]
    kick.reset(env.actions)
    for obs in observations:
        expected, _ = model.predict(obs, deterministic=True)
        np.testing.assert_allclose(kick.act(obs, 0), expected, atol=1e-6)


@pytest.mark.parametrize(("obs", "act", "needle"), [
    (50, 28, "observation size 50 matches no kicklab robot"),
    (120, 10, "action size 10 does not fit robot 'naotoe' (28)"),
])
def test_wrong_shapes_are_one_line(tmp_path, obs, act, needle):
    """An SB3 zip whose sizes fit no robot's Table I/II is a one-line error naming them."""
    _, path = _sb3(tmp_path, obs, act)
    with pytest.raises(KicklabError, match=needle.replace("(", r"\(").replace(")", r"\)")) as e:
        read_kick_file(path)
    assert "\n" not in str(e.value)


def test_corrupt_zip_is_one_line(tmp_path):
    """Bytes that are no zip, and a zip cut short, are one-line errors naming the file."""
    junk = tmp_path / "junk.zip"
    junk.write_bytes(b"not a zip file" * 20)
    _, good = _sb3(tmp_path, 120, 28)
    cut = tmp_path / "cut.zip"
    cut.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    for path in (junk, cut):
        with pytest.raises(KicklabError, match="not a (readable zip file|stable-baselines3 "
                                               "model)") as e:
            load_kick(str(path))
        assert "\n" not in str(e.value) and path.name in str(e.value)


def test_damaged_weights_are_one_line(tmp_path):
    """A zip whose policy.pth is not a torch file is a one-line error, not a --trust hint."""
    path = tmp_path / "bad.zip"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("data", "{}")
        zf.writestr("policy.pth", b"garbage" * 10)
    with pytest.raises(KicklabError, match="policy.pth is damaged") as e:
        read_kick_file(path)
    assert "--trust" not in str(e.value) and "\n" not in str(e.value)


def test_pickled_objects_need_trust(tmp_path):
    """A policy.pth holding Python objects, not only weights, is refused naming --trust."""
    buffer = io.BytesIO()
    torch.save({"policy": Opaque()}, buffer)
    path = tmp_path / "objects.zip"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("data", "{}")
        zf.writestr("policy.pth", buffer.getvalue())
    with pytest.raises(KicklabError, match="--trust") as e:
        read_kick_file(path)
    assert "Python objects" in str(e.value)


def test_exported_zip_holds_kicklab_members(tmp_path):
    """An exported zip has SB3's members plus kicklab.json and kicklab.safetensors."""
    out = tmp_path / "k.zip"
    write_sb3_zip(NAO_WORLD1, out)
    names = set(zipfile.ZipFile(out).namelist())
    assert {"data", "policy.pth", "_stable_baselines3_version", "kicklab.json",
            "kicklab.safetensors"} <= names
