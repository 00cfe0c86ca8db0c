"""The numpy actor the pool samples with agrees with SB3's torch policy."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch

from kicklab.kickfile import policy_state
from kicklab.kicks.policy import build_actor
from kicklab.mlp import NumpyMLP, gaussian_log_prob
from kicklab.profile import load_profile
from kicklab.training import Actor, Normaliser, build_model

OBS, ACT = 12, 5


def _model(log_std: float = math.log(0.3)):
    """A straight-profile PPO model whose actor weights are far from SB3's near-zero init."""
    spaces = gym.spaces.Box(-np.inf, np.inf, (OBS,)), gym.spaces.Box(-1.0, 1.0, (ACT,))
    model = build_model(load_profile("straight"), *spaces, seed=0)
    gen = torch.Generator().manual_seed(1)
    with torch.no_grad():
        for p in model.policy.parameters():
            p.copy_(torch.randn(p.shape, generator=gen) * 0.5)
        model.policy.log_std.fill_(log_std)
    return model


def _obs(n: int) -> np.ndarray:
    return np.random.default_rng(2).normal(size=(n, OBS)).astype(np.float32)


@pytest.mark.parametrize("activation", ["tanh", "relu"])
def test_numpy_actor_computes_what_the_torch_actor_computes(activation):
    """NumpyMLP.actor gives the torch actor's output for the same tensors, to float32 rounding."""
    tensors = policy_state(_model())
    x = _obs(7)
    with torch.no_grad():
        want = build_actor(tensors, activation)(torch.as_tensor(x)).numpy()
    np.testing.assert_allclose(NumpyMLP.actor(tensors, activation)(x), want, atol=1e-5)


def test_gaussian_log_prob_is_sb3s():
    """gaussian_log_prob equals SB3's evaluate_actions log-probability of the same actions."""
    model = _model()
    x = torch.as_tensor(_obs(9))
    with torch.no_grad():
        actions = model.policy.get_distribution(x).get_actions()
        _, want, _ = model.policy.evaluate_actions(x, actions)
        mean = model.policy.get_distribution(x).distribution.mean.numpy()
    got = gaussian_log_prob(actions.numpy(), mean, model.policy.log_std.detach().numpy())
    np.testing.assert_allclose(got, want.numpy(), atol=1e-4)


def test_actor_samples_the_policy_distribution():
    """Actor's actions scatter around the policy's mean with the policy's std, and the log-probs
    it keeps are the ones PPO's update computes for those actions."""
    model = _model(log_std=math.log(0.3))
    actor = Actor(model, Normaliser(OBS, False), lambda: False)
    x = np.repeat(_obs(1), 20_000, axis=0)
    actions, extras = actor(x)
    with torch.no_grad():
        t = torch.as_tensor(x[:50])
        mean = model.policy.get_distribution(t).distribution.mean.numpy()[0]
        _, want, _ = model.policy.evaluate_actions(t, torch.as_tensor(actions[:50]))
    np.testing.assert_allclose(actions.mean(axis=0), mean, atol=0.02)
    np.testing.assert_allclose(actions.std(axis=0), 0.3, rtol=0.03)
    np.testing.assert_allclose(extras["log_prob"][:50], want.numpy(), atol=1e-4)  # ratio 1 +- 1e-4


def test_actor_sync_takes_the_new_weights():
    """After sync the actor's mean action is the updated policy's."""
    model = _model(log_std=math.log(1e-6))
    actor = Actor(model, Normaliser(OBS, False), lambda: False)
    with torch.no_grad():
        model.policy.action_net.bias.add_(1.0)
    actor.sync(model, Normaliser(OBS, False))
    x = _obs(3)
    with torch.no_grad():
        mean = model.policy.get_distribution(torch.as_tensor(x)).distribution.mean.numpy()
    np.testing.assert_allclose(actor(x)[0], mean, atol=1e-4)
