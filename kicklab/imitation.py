"""Start PPO from an open-loop kick: behaviour cloning of a keyframe kick into the policy.

The keyframe kick is played in the task's own episodes; its (observation,
action) pairs train the policy's mean (SB3's ``mlp_extractor.policy_net`` and
``action_net``) by mean squared error, and the value net on the episodes'
returns, so PPO starts from a policy that already kicks instead of from one
that stands still and never finds the ball with small exploration noise.
The learning-cycle counter is part of the observation, so the network can
represent the keyframe kick's time-indexed schedule.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from kicklab.env import make_env
from kicklab.kicks import Kick


@dataclass
class CloneReport:
    """How well the policy imitates the kick."""

    samples: int
    episodes: int
    action_mse: float
    value_mse: float
    kick_mean_distance: float
    kick_falls_per_100: float


def kick_samples(kick: Kick, env_kwargs: dict, episodes: int, seed: int, noise: float = 0.0):
    """(observations, actions, returns, mean distance, falls per 100) of the kick's episodes.

    With ``noise`` > 0 the env is driven by the kick's action plus Gaussian noise of that
    std, while the kick's own action is recorded: the states PPO's exploration visits.
    """
    rng = np.random.default_rng(seed)
    env = make_env(**env_kwargs)
    obs_rows, act_rows, ret_rows, dist, falls = [], [], [], [], []
    try:
        for s in range(episodes):
            obs, _ = env.reset(seed=seed + s)
            kick.reset(env.actions)
            done, cycle, start = False, 0, len(obs_rows)
            while not done:
                action = kick.act(obs, cycle)
                obs_rows.append(obs)
                act_rows.append(action)
                noisy = action + rng.normal(0.0, noise, action.shape) if noise else action
                obs, reward, done, _, info = env.step(np.clip(noisy, -1.0, 1.0))
                cycle += 1
            ret_rows += [reward] * (len(obs_rows) - start)  # reward only at the end
            dist.append(info["distance"])
            falls.append(info["fell"])
    finally:
        env.close()
    return (np.array(obs_rows, np.float32), np.array(act_rows, np.float32),
            np.array(ret_rows, np.float32), float(np.mean(dist)), 100.0 * float(np.mean(falls)))


def clone_into(model, norm, kick: Kick, env_kwargs: dict, episodes: int = 200, epochs: int = 200,
               seed: int = 10_000_000, noise: float = 0.02,
               fit_actions: bool = True) -> CloneReport:
    """Fit ``model``'s policy mean to ``kick`` (and its value net to the returns); sets ``norm``.

    Half the episodes play the kick as it is, half with action noise of std ``noise``
    (labelled with the kick's own actions), so the clone also knows what to do off the
    kick's exact path.  With ``fit_actions=False`` only the value net is fitted (a residual
    run, whose policy adds to the kick instead of imitating it; ``action_mse`` is then nan).
    """
    half = episodes // 2
    clean = kick_samples(kick, env_kwargs, half, seed)
    noisy = kick_samples(kick, env_kwargs, episodes - half, seed + episodes, noise)
    obs, kick_actions, returns = (np.concatenate([a, b]) for a, b in zip(clean[:3], noisy[:3]))
    distance, falls = clean[3], clean[4]
    if norm.enabled:
        norm.rms.update(obs.astype(np.float64))
    x = torch.as_tensor(norm(obs))
    policy = model.policy
    if fit_actions:
        params = [*policy.mlp_extractor.parameters(), *policy.action_net.parameters(),
                  *policy.value_net.parameters()]
    else:
        params = [*policy.mlp_extractor.value_net.parameters(), *policy.value_net.parameters()]
    opt = torch.optim.Adam(params, lr=1e-3)
    y, r = torch.as_tensor(kick_actions), torch.as_tensor(returns)
    gen = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        for idx in torch.randperm(len(x), generator=gen).split(256):
            a_loss, v_loss = _losses(policy, x[idx], y[idx], r[idx])
            opt.zero_grad()
            (a_loss + 0.1 * v_loss if fit_actions else 0.1 * v_loss).backward()
            opt.step()
    with torch.no_grad():
        a_loss, v_loss = _losses(policy, x, y, r)
    a_mse = float(a_loss) if fit_actions else float("nan")
    return CloneReport(len(x), episodes, a_mse, float(v_loss), distance, falls)


def _losses(policy, x: torch.Tensor, y: torch.Tensor, r: torch.Tensor):
    latent_pi, latent_vf = policy.mlp_extractor(x)
    mean = policy.action_net(latent_pi)
    value = policy.value_net(latent_vf).squeeze(-1)
    return torch.mean((mean - y) ** 2), torch.mean((value - r) ** 2)
