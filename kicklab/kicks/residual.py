"""Residual kicks: PPO's action added to a base kick's, with no behaviour cloning.

A run with ``residual = true`` (profile) trains PPO on what it adds to its ``--init`` kick, a
keyframe or reach kick, instead of cloning that kick into the network first.  Cloning a tuned
aim kick cost ~12 of its 61.5 reward points (docs/benchmarks/aiming.md, "Aim kicks"): these
kicks move with action errors of 0.01.  Here the policy starts with its action layer at
zero, so the run's first rollouts play the base kick itself, plus PPO's exploration noise.

Both halves use one formula, ``combine``: during training ``ResidualEnv`` adds the base
kick's action to the sampled one inside the env; a trained ``ResidualKick`` adds it to the
policy's deterministic mean.

The kick file of a residual run carries its base, so it plays without the files it was
trained from: the metadata's ``base`` entry holds the base's TOML text (and, for a reach
kick on a trained kick, that kick's metadata), and that kick's tensors are stored with the
prefix ``base/``.  A reach kick's trained kick may itself be a residual kick: its own base
then nests one level deeper (its spec inside, its tensors under ``base/base/``).
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from kicklab.errors import KicklabError
from kicklab.layout import ActionMap
from kicklab.robot import WORLD_VERSION

CALIBRATION_PREFIX = "calibration/"  #: a calibrated kick's command model (kicks.calibrated)
BASE_PREFIX = "base/"  #: tensor-name prefix of the base kick's tensors in a kick file
BASE_KINDS = ("keyframe", "reach", "policy", "residual")


def combine(base_action: np.ndarray, residual: np.ndarray) -> np.ndarray:
    """The env action: the base kick's plus the residual (clipped to the action space, as
    SB3 clips a sampled action), clipped to [-1, 1]."""
    total = np.asarray(base_action, np.float64) + np.clip(residual, -1.0, 1.0)
    return np.clip(total, -1.0, 1.0).astype(np.float32)


class ResidualEnv(gym.Wrapper):
    """A kick env whose actions are added to ``base``'s (the training side of a residual run;
    given a ``ResidualKick``, its base: the run goes on adding to the same base)."""

    def __init__(self, env: gym.Env, base) -> None:
        super().__init__(env)
        from kicklab.kicks.carried import residual_base

        self.base = residual_base(base)
        self._obs: np.ndarray | None = None
        self._cycle = 0

    @property
    def actions(self) -> ActionMap:
        """The wrapped env's action map."""
        return self.env.unwrapped.actions

    def reset(self, **kwargs):
        """Reset the env and the base kick."""
        obs, info = self.env.reset(**kwargs)
        self.base.reset(self.actions)
        self._obs, self._cycle = obs, 0
        return obs, info

    def step(self, action):
        """One learning cycle with the base kick's action plus ``action``."""
        if self._obs is None:
            raise RuntimeError("step() called before reset()")
        env_action = combine(self.base.act(self._obs, self._cycle), action)
        obs, reward, terminated, truncated, info = self.env.step(env_action)
        self._obs, self._cycle = obs, self._cycle + 1
        return obs, reward, terminated, truncated, info


class ResidualKick:
    """A trained residual policy on its base kick."""

    def __init__(self, base, policy) -> None:
        if base.robot != policy.robot:
            raise KicklabError(f"residual kick {policy.name!r} is for {policy.robot!r}, "
                               f"its base {base.name!r} for {base.robot!r}")
        self.base, self.policy = base, policy
        self.name, self.robot, self.meta = policy.name, policy.robot, policy.meta

    def reset(self, actions: ActionMap) -> None:
        """Reset the base kick and the policy."""
        self.base.reset(actions)
        self.policy.reset(actions)

    def act(self, obs: np.ndarray, cycle: int) -> np.ndarray:
        """The base kick's action plus the policy's deterministic one."""
        return combine(self.base.act(obs, cycle), self.policy.act(obs, cycle))


# --- the base inside a kick file ---------------------------------------------------------
def pack_base(path: Path, nested: bool = False) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """(tensors, spec) that rebuild the kick file ``path`` without it: a keyframe or reach
    kick's TOML text, a trained kick's metadata and tensors (names prefixed ``base/``).

    Given a residual kick file itself (a run from it goes on adding to the same base), the
    base it carries.  As the base of a reach kick (``nested``), a residual kick file is kept
    whole: its own tensors under ``base/``, those of its base (already ``base/`` in the file)
    one level deeper."""
    from kicklab.kickfile import read_kick_file
    from kicklab.kicks.reach import base_file_of, is_reach_file

    path = Path(path)
    if path.suffix == ".kick":
        tensors, meta = read_kick_file(path)
        if "base" in meta and not nested:
            return ({k: v for k, v in tensors.items() if k.startswith(BASE_PREFIX)},
                    dict(meta["base"]))
        stored = {BASE_PREFIX + k: v for k, v in tensors.items()}
        if "base" in meta:
            own_meta = {k: v for k, v in meta.items() if k != "base"}
            return stored, {"kind": "residual", "meta": own_meta, "base": dict(meta["base"])}
        return stored, {"kind": "policy", "meta": meta}
    text = path.read_text()
    if not is_reach_file(path):
        return {}, {"kind": "keyframe", "name": path.name, "toml": text}
    tensors, inner = pack_base(base_file_of(path, tomllib.loads(text)), nested=True)
    return tensors, {"kind": "reach", "name": path.name, "toml": text, "base": inner}


def unpack_base(tensors: Mapping[str, torch.Tensor], spec: Mapping[str, Any],
                prefix: str = BASE_PREFIX, world: int = WORLD_VERSION):
    """The base kick that ``pack_base`` stored (its tensors named under ``prefix``), as it
    plays in the ``world`` of the kick file that packs it (carried if it is another)."""
    from kicklab.kicks.carried import carry

    kind = spec.get("kind") if isinstance(spec, Mapping) else None
    if kind not in BASE_KINDS:
        raise KicklabError(f"residual kick: unknown base kind {kind!r} (known: "
                           f"{', '.join(BASE_KINDS)})")
    kick, own_world = _unpack(tensors, spec, kind, prefix)
    return carry(kick, own_world, world)


def _unpack(tensors, spec, kind: str, prefix: str):
    """(the packed kick in its own world, that world)."""
    from kicklab.kicks import keyframe_from_raw
    from kicklab.kicks.carried import world_of
    from kicklab.kicks.policy import PolicyKick
    from kicklab.kicks.reach import reach_from_raw

    if kind in ("policy", "residual"):
        deeper = prefix + BASE_PREFIX
        own = {k[len(prefix):]: v for k, v in tensors.items()
               if k.startswith(prefix) and not k.startswith(deeper)}
        policy, world = PolicyKick(own, spec["meta"]), world_of(spec["meta"])
        if kind == "policy":
            return policy, world
        return ResidualKick(unpack_base(tensors, spec["base"], deeper, world), policy), world
    where = Path(f"{spec.get('name', 'base')} (inside the kick file)")
    raw = tomllib.loads(str(spec["toml"]))
    world = world_of(raw)
    if kind == "keyframe":
        return keyframe_from_raw(where, raw), world
    return reach_from_raw(where, raw, unpack_base(tensors, spec["base"], prefix, world)), world


def own_tensors(tensors: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """A kick file's tensors without its base's."""
    return {k: v for k, v in tensors.items() if not k.startswith((BASE_PREFIX, CALIBRATION_PREFIX))}
