"""Kick files: a trained kick as one safetensors file ``<name>.kick``.

The file holds the tensors of an SB3 ``ActorCriticPolicy.state_dict()`` and,
when the policy saw normalised observations, the normaliser's ``obs_rms.mean``
and ``obs_rms.var``.  Its safetensors metadata has one key, ``kicklab``, whose
value is a JSON object: format version, kind ``ppo``, name, robot, task,
``layout_version``, ``obs_size``, ``action_size``, ``action_map``, ``net_arch``
(the policy's hidden layers), ``activation``, ``obs_clip`` (with a normaliser),
``profile``, ``command``, ``seed``, ``metrics`` and ``created`` (ISO time).

Reading a kick file never unpickles anything.  An SB3 ``.zip`` needs
unpickling, which can run code, so it is read only with ``trust=True``.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors import SafetensorError, safe_open
from safetensors.torch import save as safetensors_bytes

from kicklab import atomic
from kicklab.errors import KicklabError
from kicklab.layout import LAYOUT_VERSION, obs_size
from kicklab.robot import ROBOTS, WORLD_VERSION

FORMAT_VERSION = 1
META_KEY = "kicklab"
OBS_RMS_MEAN, OBS_RMS_VAR = "obs_rms.mean", "obs_rms.var"
OBS_CLIP = 10.0  #: observation clip of the normaliser, as SB3's VecNormalize
OBS_EPS = 1e-8  #: added to the variance before the square root, as VecNormalize
_HIDDEN = re.compile(r"mlp_extractor\.policy_net\.(\d+)\.weight")
_ACTION_NET = "action_net"
#: the caller must give these; the rest has defaults or is read from the tensors
_GIVEN = ("name", "robot", "task", "action_map")
_REQUIRED = (*_GIVEN, "format", "kind", "layout_version", "obs_size", "action_size",
             "net_arch", "activation")


# --- the policy network's tensors ----------------------------------------------------------
def actor_layer_keys(tensors: Mapping[str, torch.Tensor]) -> list[str]:
    """Prefixes of the actor's linear layers in order: hidden layers, then ``action_net``."""
    hidden = sorted(int(m.group(1)) for k in tensors if (m := _HIDDEN.fullmatch(k)))
    keys = [f"mlp_extractor.policy_net.{i}" for i in hidden] + [_ACTION_NET]
    missing = [k for k in keys if f"{k}.weight" not in tensors or f"{k}.bias" not in tensors]
    if not hidden or missing:
        raise KicklabError("the tensors are not an SB3 MlpPolicy with a policy network "
                           f"(missing {', '.join(missing) or 'mlp_extractor.policy_net.*'})")
    return keys


def _shape_meta(tensors: Mapping[str, torch.Tensor]) -> dict[str, Any]:
    """obs_size, action_size and net_arch as the actor's weights say."""
    keys = actor_layer_keys(tensors)
    weights = [tensors[f"{k}.weight"] for k in keys]
    return {"obs_size": int(weights[0].shape[1]), "action_size": int(weights[-1].shape[0]),
            "net_arch": [int(w.shape[0]) for w in weights[:-1]]}


def robot_for_obs_size(size: int) -> str:
    """The robot whose observation has ``size`` values (120 naotoe, 92 nao)."""
    sizes = {obs_size(spec): name for name, spec in ROBOTS.items()}
    if size not in sizes:
        known = ", ".join(f"{n} {r}" for n, r in sizes.items())
        raise KicklabError(f"observation size {size} matches no kicklab robot ({known})")
    return sizes[size]


def normaliser_stats(tensors: Mapping[str, torch.Tensor]) -> tuple[np.ndarray, np.ndarray] | None:
    """(mean, var) of the observation normaliser stored with a kick, or None."""
    if OBS_RMS_MEAN not in tensors:
        return None
    return (tensors[OBS_RMS_MEAN].double().numpy().copy(),
            tensors[OBS_RMS_VAR].double().numpy().copy())


# --- metadata --------------------------------------------------------------------------------
def _complete_meta(tensors: Mapping[str, torch.Tensor], meta: Mapping[str, Any],
                   normalised: bool) -> dict[str, Any]:
    """The caller's metadata with defaults and the sizes read from the tensors, checked."""
    missing = [k for k in _GIVEN if k not in meta]
    if missing:
        raise ValueError(f"kick metadata lacks {', '.join(missing)}")
    shapes = _shape_meta(tensors)
    for key, value in shapes.items():
        given = meta.get(key, value)
        if (list(given) if key == "net_arch" else given) != value:
            raise ValueError(f"kick metadata says {key} = {meta[key]}, the tensors {value}")
    defaults = {"format": FORMAT_VERSION, "kind": "ppo", "layout_version": LAYOUT_VERSION,
                "world": WORLD_VERSION, "activation": "tanh", "profile": {}, "command": "",
                "seed": None,
                "metrics": {}, "created": datetime.now(UTC).isoformat(timespec="seconds")}
    out = {**defaults, **meta, **shapes}
    out["obs_clip"] = float(meta.get("obs_clip", OBS_CLIP)) if normalised else None
    return out


def _json_default(value: Any) -> Any:
    """numpy scalars and arrays as plain JSON values."""
    if isinstance(value, (np.generic, np.ndarray)):
        return value.tolist()
    raise TypeError(f"kick metadata value {value!r} is not JSON")


def _check_meta(meta: Any, path: Path) -> dict[str, Any]:
    if not isinstance(meta, dict):
        raise KicklabError(f"{path}: not a kicklab kick file (bad metadata)")
    missing = [k for k in _REQUIRED if k not in meta]
    if missing:
        raise KicklabError(f"{path}: kick file metadata lacks {', '.join(missing)}")
    if not isinstance(meta["format"], int) or meta["format"] > FORMAT_VERSION:
        raise KicklabError(f"{path}: kick file format {meta['format']!r} is newer than this "
                           f"kicklab reads ({FORMAT_VERSION}); update kicklab")
    if meta["kind"] != "ppo":
        raise KicklabError(f"{path}: unsupported kick kind {meta['kind']!r} (known: ppo)")
    return meta


# --- writing and reading ---------------------------------------------------------------------
def save_kick_file(path: str | Path, policy_state: dict[str, torch.Tensor], meta: dict,
                   obs_rms: tuple[np.ndarray, np.ndarray] | None = None,
                   extra: Mapping[str, torch.Tensor] | None = None) -> None:
    """Write a kick file atomically: the policy tensors, the normaliser and the metadata.

    ``meta`` needs name, robot, task and action_map; obs_size, action_size and
    net_arch are read from the tensors, the rest defaults (format, kind ``ppo``,
    layout_version, world: this kicklab's, activation ``tanh``, created now).  ``extra``
    tensors (a residual kick's base, ``kicklab.kicks.residual``) are stored as they are.
    A failed write leaves an existing file at ``path`` intact and no temp file.
    """
    full = _complete_meta(policy_state, meta, obs_rms is not None)
    tensors = {k: v.detach().cpu().contiguous()
               for k, v in {**(extra or {}), **policy_state}.items()}
    if obs_rms is not None:
        for key, array in zip((OBS_RMS_MEAN, OBS_RMS_VAR), obs_rms):
            tensors[key] = torch.from_numpy(np.array(array, dtype=np.float64))
    data = safetensors_bytes(tensors, metadata={META_KEY: json.dumps(full, default=_json_default)})
    try:
        atomic.write_with(path, lambda tmp: tmp.write_bytes(data))
    except OSError as exc:
        raise KicklabError(f"cannot write kick file {path}: {exc.strerror or exc}") from None


def read_kick_file(path: str | Path, trust: bool = False) -> tuple[dict[str, torch.Tensor], dict]:
    """(tensors, metadata) of a kick file; an SB3 ``.zip`` only with ``trust=True``."""
    path = Path(path)
    if path.suffix == ".zip":
        if not trust:
            raise KicklabError(f"{path} is a stable-baselines3 model; loading it unpickles "
                               "Python objects, which can run code: pass --trust if you "
                               "trust where it came from")
        return _read_sb3_zip(path)
    try:
        with safe_open(str(path), framework="pt") as f:
            header = f.metadata() or {}
            tensors = {k: f.get_tensor(k) for k in f.keys()}
    except FileNotFoundError:
        raise KicklabError(f"no such kick file: {path}") from None
    except OSError as exc:
        raise KicklabError(f"cannot read kick file {path}: {exc.strerror or exc}") from None
    except SafetensorError:
        raise KicklabError(f"{path}: not a kicklab kick file (not safetensors)") from None
    if META_KEY not in header:
        raise KicklabError(f"{path}: not a kicklab kick file (no '{META_KEY}' metadata)")
    try:
        meta = json.loads(header[META_KEY])
    except json.JSONDecodeError:
        raise KicklabError(f"{path}: not a kicklab kick file (metadata is not JSON)") from None
    return tensors, _check_meta(meta, path)


def _read_sb3_zip(path: Path) -> tuple[dict[str, torch.Tensor], dict]:
    """Load a trusted SB3 PPO zip and describe it as far as it is known."""
    from stable_baselines3 import PPO

    if not path.is_file():
        raise KicklabError(f"no such kick file: {path}")
    try:
        model = PPO.load(path, device="cpu")
    except Exception as exc:  # whatever the unpickling raises: one line naming the file
        raise KicklabError(f"{path}: cannot load as a stable-baselines3 PPO model: "
                           f"{type(exc).__name__}: {exc}") from None
    tensors = policy_state(model)
    size = int(model.observation_space.shape[0])
    meta = {"name": path.stem, "robot": robot_for_obs_size(size), "task": None,
            "action_map": None, "activation": model.policy.activation_fn.__name__.lower(),
            "command": f"converted from {path.name}", "seed": model.seed}
    full = _complete_meta(tensors, meta, normalised=False)
    return tensors, _check_meta(full, path)


# --- SB3 models ------------------------------------------------------------------------------
def policy_state(model) -> dict[str, torch.Tensor]:
    """The policy tensors of an SB3 model, detached copies on the CPU."""
    return {k: v.detach().cpu().clone() for k, v in model.policy.state_dict().items()}


def _mismatch(own: Mapping[str, torch.Tensor], given: Mapping[str, torch.Tensor]) -> str:
    """What keeps ``given`` from loading into ``own``: '' when it fits."""
    missing, extra = sorted(set(own) - set(given)), sorted(set(given) - set(own))
    if missing or extra:
        return f"missing {missing[:3]}, unexpected {extra[:3]}"
    for key, tensor in own.items():
        if tuple(given[key].shape) != tuple(tensor.shape):
            return f"{key} is {tuple(given[key].shape)}, the model's {tuple(tensor.shape)}"
    return ""


def _describe(tensors: Mapping[str, torch.Tensor], meta: Mapping[str, Any] | None) -> str:
    if meta is not None:
        return (f"kick {meta.get('name')!r} (robot {meta.get('robot')!r}, layout "
                f"{meta.get('layout_version')}, net {meta.get('net_arch')})")
    try:
        shapes = _shape_meta(tensors)
        robot = robot_for_obs_size(shapes["obs_size"])
    except KicklabError:
        return "the kick"
    return f"the kick (robot {robot!r}, net {shapes['net_arch']})"


def load_policy_state(model, tensors: Mapping[str, torch.Tensor],
                      meta: Mapping[str, Any] | None = None) -> None:
    """Load a kick's policy tensors into an SB3 model (strict); a mismatch is a KicklabError.

    With ``meta`` (from ``read_kick_file``) the kick's observation layout must be
    this kicklab's, and errors name the kick, its robot and layout.
    """
    if meta is not None and meta.get("layout_version") != LAYOUT_VERSION:
        raise KicklabError(f"{_describe(tensors, meta)} uses another observation layout than "
                           f"this kicklab ({LAYOUT_VERSION}): retrain the kick")
    given = {k: v for k, v in tensors.items() if k not in (OBS_RMS_MEAN, OBS_RMS_VAR)}
    problem = _mismatch(model.policy.state_dict(), given)
    if problem:
        sizes = f"obs {model.observation_space.shape[0]}, actions {model.action_space.shape[0]}"
        raise KicklabError(f"{_describe(tensors, meta)} does not fit this model ({sizes}): "
                           f"{problem}")
    model.policy.load_state_dict(given, strict=True)
