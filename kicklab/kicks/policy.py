"""``PolicyKick``: a trained network from a kick file, acting as a ``Kick``.

The actor of the SB3 policy (hidden layers, activation, ``action_net``) is
rebuilt in plain torch from the file's tensors; the observation is normalised
with the stored statistics exactly as SB3's ``VecNormalize`` does, and the
action is the deterministic mean clipped to [-1, 1], as SB3's
``predict(obs, deterministic=True)`` returns it.

A straight kick (task "straight") saw the desired direction and distance fixed at the
straight task's values in training, so their normaliser variance sits at its floor: it is
played with those two inputs set back to those values, and kicks straight whatever a
multi-directional env asks of it.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch

from kicklab.errors import KicklabError
from kicklab.kickfile import (
    OBS_CLIP,
    OBS_EPS,
    actor_layer_keys,
    normaliser_stats,
    read_kick_file,
)
from kicklab.layout import DISTANCE_SCALE, LAYOUT_VERSION, ActionMap, task_columns
from kicklab.rewards import STRAIGHT_DIRECTION, STRAIGHT_DISTANCE
from kicklab.robot import WORLD_VERSION, get_robot

ACTIVATIONS: dict[str, type[torch.nn.Module]] = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}


def build_actor(tensors: Mapping[str, torch.Tensor], activation: str = "tanh") -> torch.nn.Module:
    """The actor network (obs -> action mean) of an SB3 MlpPolicy's tensors, for inference."""
    if activation not in ACTIVATIONS:
        raise KicklabError(f"unknown activation {activation!r}; known: {', '.join(ACTIVATIONS)}")
    keys = actor_layer_keys(tensors)
    modules: list[torch.nn.Module] = []
    for i, key in enumerate(keys):
        weight, bias = tensors[f"{key}.weight"], tensors[f"{key}.bias"]
        layer = torch.nn.Linear(weight.shape[1], weight.shape[0])
        with torch.no_grad():
            layer.weight.copy_(weight)
            layer.bias.copy_(bias)
        modules.append(layer)
        if i < len(keys) - 1:
            modules.append(ACTIVATIONS[activation]())
    return torch.nn.Sequential(*modules).eval().requires_grad_(False)


class PolicyKick:
    """A trained kick: the policy network of a kick file, with its observation normaliser."""

    def __init__(self, tensors: Mapping[str, torch.Tensor], meta: Mapping[str, Any]) -> None:
        self.name, self.robot = str(meta["name"]), str(meta["robot"])
        self.meta = dict(meta)
        self.obs_size, self.action_size = int(meta["obs_size"]), int(meta["action_size"])
        self.actor = build_actor(tensors, str(meta["activation"]))
        stats = normaliser_stats(tensors)
        self._mean, self._std = (None, None) if stats is None else \
            (stats[0], np.sqrt(stats[1] + OBS_EPS))
        self._clip = float(meta.get("obs_clip") or OBS_CLIP)
        self._ready = False
        self._fixed = straight_inputs(self.robot) if meta.get("task") == "straight" else None

    @classmethod
    def from_file(cls, path: str | Path, trust: bool = False, world: int = WORLD_VERSION):
        """The kick of a ``.kick`` file or an SB3 ``.zip`` (read as weights; one that loads
        only by unpickling needs ``trust``) for this layout: a
        ``PolicyKick``, or a ``ResidualKick`` on the base the file carries; a file made in
        an older world than ``world`` (this one, unless a kick file of another world loads
        it as its base) is carried into it (``kicklab.kicks.carried``)."""
        from kicklab.kicks.residual import ResidualKick, own_tensors, unpack_base

        tensors, meta = read_kick_file(path, trust=trust)
        if meta["layout_version"] != LAYOUT_VERSION:
            raise KicklabError(f"kick file {path} uses observation layout "
                               f"{meta['layout_version']}; this kicklab uses layout "
                               f"{LAYOUT_VERSION}: retrain the kick")
        from kicklab.kicks.carried import carry, world_of

        made_in = world_of(meta)
        if "base" not in meta:
            return carry(calibrate(cls(own_tensors(tensors), meta), tensors, meta, path),
                         made_in, world)
        try:
            base = unpack_base(tensors, meta["base"], world=made_in)
        except (KeyError, TypeError, tomllib.TOMLDecodeError) as e:
            raise KicklabError(f"kick file {path}: its base kick is damaged ({e!r})") from None
        except KicklabError as e:
            raise KicklabError(f"kick file {path}: its base kick: {e}") from None
        kick = ResidualKick(base, cls(own_tensors(tensors), meta))
        return carry(calibrate(kick, tensors, meta, path), made_in, world)

    def reset(self, actions: ActionMap) -> None:
        """Check that the env maps actions as the kick was trained with."""
        mode = self.meta.get("action_map")
        if actions.size != self.action_size or mode not in (None, actions.mode):
            raise KicklabError(f"kick {self.name!r} was trained with action map {mode!r} "
                               f"({self.action_size} actions); the env uses {actions.mode!r} "
                               f"({actions.size} actions)")
        self._ready = True

    def normalise(self, obs: np.ndarray) -> np.ndarray:
        """The observation as the network saw it (VecNormalize: clip((o - mean) / std))."""
        if self._mean is None:
            return np.asarray(obs, dtype=np.float32)
        z = (np.asarray(obs) - self._mean) / self._std
        return np.clip(z, -self._clip, self._clip).astype(np.float32)

    def act(self, obs: np.ndarray, cycle: int) -> np.ndarray:
        """The deterministic action for ``obs``, clipped to [-1, 1] (``cycle`` is unused)."""
        if not self._ready:
            raise RuntimeError("PolicyKick.reset(actions) must be called first")
        if np.shape(obs) != (self.obs_size,):
            raise KicklabError(f"kick {self.name!r} expects {self.obs_size} observations, "
                               f"got shape {np.shape(obs)}")
        if self._fixed is not None:
            obs = np.array(obs)
            obs[self._fixed[0]] = self._fixed[1]
        with torch.inference_mode():
            mean = self.actor(torch.from_numpy(self.normalise(obs))).numpy()
        return np.clip(mean, -1.0, 1.0)


def calibrate(kick, tensors: Mapping[str, torch.Tensor], meta: Mapping[str, Any], path):
    """``kick`` wrapped in a ``CalibratedKick`` when the file carries a command model."""
    if "calibration" not in meta:
        return kick
    from kicklab.kicks.calibrated import CalibratedKick, CommandModel

    try:
        info = meta["calibration"]
        return CalibratedKick(kick, CommandModel.from_tensors(tensors, info), info["features"])
    except (KeyError, TypeError) as e:
        raise KicklabError(f"kick file {path}: its calibration is damaged ({e!r})") from None
    except KicklabError as e:
        raise KicklabError(f"kick file {path}: {e}") from None


def straight_inputs(robot: str) -> tuple[list[int], np.ndarray]:
    """(columns, values) of the desired direction and distance as the straight task sets them."""
    cols = list(task_columns(get_robot(robot)))
    return cols, np.array([STRAIGHT_DIRECTION, STRAIGHT_DISTANCE * DISTANCE_SCALE])
