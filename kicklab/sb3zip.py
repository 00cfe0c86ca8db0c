"""Kick files written as stable-baselines3 PPO ``.zip`` models.

``write_sb3_zip`` rebuilds the SB3 ``PPO`` a trained kick came from (an ``MlpPolicy`` with
the kick's hidden layers and activation, spaces of the kick's observation and action sizes),
loads the kick's policy tensors into it and saves it with SB3's own ``save``, so that
``PPO.load`` reads it.  Two members are added for kicklab: ``kicklab.json``, the kick's
metadata, and ``kicklab.safetensors``, the tensors that are not the policy's (the
observation normaliser, a residual kick's base, a command model), when there are any.
``kicklab.kickfile.read_kick_file`` reads such a zip back without unpickling anything, and
the kick plays exactly as the file it came from.

What SB3 alone makes of the zip: ``predict`` gives the policy's action, which is the kick's
only for a kick without a normaliser, base or command model; ``kicklab.json`` says what else
the kick needs (``sb3_note``).
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from safetensors.torch import save as safetensors_bytes
from stable_baselines3 import PPO

from kicklab import atomic
from kicklab.errors import KicklabError
from kicklab.kickfile import (
    MLP_PREFIXES,
    OBS_RMS_MEAN,
    OBS_RMS_VAR,
    ZIP_META,
    ZIP_TENSORS,
    load_policy_state,
    read_kick_file,
)
from kicklab.kicks.policy import ACTIVATIONS

_VALUE_NET = "mlp_extractor.value_net.{}.weight"


class _Spaces(gym.Env):
    """An env that only has spaces: what SB3's PPO constructor needs to build the policy."""

    def __init__(self, obs_size: int, action_size: int) -> None:
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (obs_size,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (action_size,), np.float32)

    def reset(self, *, seed=None, options=None):
        """Not playable: the zip is written, never stepped."""
        raise RuntimeError("an SB3 export model has no env")

    def step(self, action):
        """Not playable: the zip is written, never stepped."""
        raise RuntimeError("an SB3 export model has no env")


def split_tensors(tensors: dict[str, torch.Tensor]) -> tuple[dict, dict]:
    """(the SB3 policy's tensors, the rest: normaliser, base, command model)."""
    own = {k: v for k, v in tensors.items()
           if k.startswith(MLP_PREFIXES) and k not in (OBS_RMS_MEAN, OBS_RMS_VAR)}
    return own, {k: v for k, v in tensors.items() if k not in own}


def value_arch(tensors: dict[str, torch.Tensor]) -> list[int]:
    """The value network's hidden layer sizes."""
    sizes, i = [], 0
    while _VALUE_NET.format(i) in tensors:
        sizes.append(int(tensors[_VALUE_NET.format(i)].shape[0]))
        i += 2  # Linear, activation, Linear, ...
    return sizes


def sb3_model(policy: dict[str, torch.Tensor], meta: dict) -> PPO:
    """An SB3 PPO whose policy holds ``policy`` (strict), for the kick of ``meta``."""
    activation = str(meta["activation"])
    if activation not in ACTIVATIONS:
        raise KicklabError(f"kick {meta['name']!r}: activation {activation!r} has no SB3 "
                           "counterpart here")
    kwargs = {"net_arch": {"pi": list(meta["net_arch"]), "vf": value_arch(policy)},
              "activation_fn": ACTIVATIONS[activation]}
    model = PPO("MlpPolicy", _Spaces(int(meta["obs_size"]), int(meta["action_size"])),
                n_steps=64, batch_size=64, device="cpu", policy_kwargs=kwargs)
    model.seed = meta.get("seed")  # recorded only: seeding here would reseed the process
    load_policy_state(model, policy, meta)
    return model


def sb3_note(meta: dict, extra: dict[str, torch.Tensor]) -> str:
    """What an SB3 user must add to the policy's action to play the kick."""
    needs = []
    if OBS_RMS_MEAN in extra:
        needs.append("observations normalised as VecNormalize does (clip((obs - mean) / "
                     f"sqrt(var + 1e-8), +-{meta.get('obs_clip')}); mean and var are "
                     f"{OBS_RMS_MEAN} and {OBS_RMS_VAR} in {ZIP_TENSORS})")
    if "base" in meta:
        needs.append("the base kick's action added (a residual kick; the base is in "
                     f"{ZIP_META} 'base' and {ZIP_TENSORS})")
    if "calibration" in meta:
        needs.append("the command model's desired inputs (a calibrated kick)")
    if meta.get("task") == "straight":
        needs.append("the desired direction and distance inputs at the straight task's values")
    plain = "SB3's predict(obs, deterministic=True) plays this kick"
    return plain + (" given " + "; ".join(needs) if needs else " as it is") + \
        "; kicklab plays it whole (kicklab eval, kicklab render --kick)"


def zip_bytes(tensors: dict[str, torch.Tensor], meta: dict) -> bytes:
    """The SB3 zip of a kick's (tensors, metadata), kicklab's two members added."""
    policy, extra = split_tensors(tensors)
    buffer = io.BytesIO()
    sb3_model(policy, meta).save(buffer)
    own = {**meta, "sb3_note": sb3_note(meta, extra)}
    with zipfile.ZipFile(buffer, "a", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(ZIP_META, json.dumps(own, indent=1))
        if extra:
            zf.writestr(ZIP_TENSORS, safetensors_bytes(
                {k: v.detach().cpu().contiguous() for k, v in extra.items()}))
    return buffer.getvalue()


def write_sb3_zip(source: str | Path, out: str | Path, trust: bool = False) -> dict:
    """Write the trained kick file ``source`` (a ``.kick`` or a zip) as an SB3 PPO zip at
    ``out``, atomically; returns the kick's metadata."""
    tensors, meta = read_kick_file(source, trust=trust)
    data = zip_bytes(tensors, meta)
    try:
        atomic.write_with(out, lambda tmp: tmp.write_bytes(data))
    except OSError as exc:
        raise KicklabError(f"cannot write {out}: {exc.strerror or exc}") from None
    return meta
