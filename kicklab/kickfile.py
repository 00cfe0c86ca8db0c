"""Kick files: a trained kick as one safetensors file ``<name>.kick``.

The file holds the tensors of an SB3 ``ActorCriticPolicy.state_dict()`` and,
when the policy saw normalised observations, the normaliser's ``obs_rms.mean``
and ``obs_rms.var``.  Its safetensors metadata has one key, ``kicklab``, whose
value is a JSON object: format version, kind ``ppo``, name, robot, task,
``layout_version``, ``obs_size``, ``action_size``, ``action_map``, ``net_arch``
(the policy's hidden layers), ``activation``, ``obs_clip`` (with a normaliser),
``profile``, ``command``, ``seed``, ``metrics`` and ``created`` (ISO time).

Reading a kick file never unpickles anything, nor does reading a stable-baselines3
PPO ``.zip``: its ``policy.pth`` is loaded as plain weights (``torch.load(...,
weights_only=True)``) and only the plain JSON fields of its ``data`` are read (those SB3
stored as base64 cloudpickle are left alone).  The sizes must be a kicklab robot's
(Table I observation, Table II action).  A zip that kicklab wrote (``kicklab.sb3zip``)
also holds ``kicklab.json`` (the kick's metadata, as above) and, when the kick has any,
``kicklab.safetensors`` (the normaliser, a residual kick's base, a command model).  Only a
zip that does not load that way (no ``policy.pth``, or one holding Python objects) needs
unpickling, which can run code: it is read with SB3's loader and only with ``trust=True``.
"""

from __future__ import annotations

import io
import json
import re
import zipfile
from collections.abc import Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors import SafetensorError, safe_open
from safetensors.torch import load as safetensors_load
from safetensors.torch import save as safetensors_bytes

from kicklab import atomic
from kicklab.errors import KicklabError
from kicklab.layout import LAYOUT_VERSION, obs_size
from kicklab.robot import ROBOTS, WORLD_VERSION, get_robot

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
#: members of an SB3 zip that kicklab reads, and the two kicklab adds to the zips it writes
SB3_POLICY, SB3_DATA = "policy.pth", "data"
ZIP_META, ZIP_TENSORS = "kicklab.json", "kicklab.safetensors"
#: the tensor-name prefixes of an SB3 MlpPolicy (ActorCriticPolicy with FlattenExtractor)
MLP_PREFIXES = ("mlp_extractor.", "action_net.", "value_net.", "log_std")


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
    """(tensors, metadata) of a kick file or an SB3 ``.zip`` (one that loads only by
    unpickling: with ``trust=True`` alone)."""
    path = Path(path)
    if path.suffix == ".zip":
        try:
            return read_sb3_zip(path)
        except NeedsTrust as exc:
            if not trust:
                raise KicklabError(f"{exc}: loading it with stable-baselines3 unpickles Python "
                                   "objects, which can run code: pass --trust if you trust "
                                   "where it came from") from None
        return _read_sb3_zip_trusted(path)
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


def _read_sb3_zip_trusted(path: Path) -> tuple[dict[str, torch.Tensor], dict]:
    """Load a trusted SB3 PPO zip with SB3's loader and describe it as far as it is known."""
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


# --- SB3 zips as weights ----------------------------------------------------------------------
class NeedsTrust(KicklabError):
    """An SB3 zip that loads only by unpickling (no plain-weights ``policy.pth``)."""


def read_sb3_zip(path: str | Path) -> tuple[dict[str, torch.Tensor], dict]:
    """(tensors, metadata) of an SB3 PPO zip from its ``policy.pth`` weights and its JSON,
    nothing unpickled; ``NeedsTrust`` when it cannot load that way.  Sizes that fit no
    kicklab robot, and damaged files, are one-line ``KicklabError``s."""
    path = Path(path)
    if not path.is_file():
        raise KicklabError(f"no such kick file: {path}")
    try:
        with zipfile.ZipFile(path) as zf:
            state, data, meta, extra = _zip_members(zf, path)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, ValueError, OSError) as exc:
        raise KicklabError(f"{path}: not a readable zip file ({_first_line(exc)})") from None
    meta = _own_zip_meta(path, state, meta) if meta is not None else \
        _foreign_zip_meta(path, state, data)
    _check_sizes(path, meta)
    return {**extra, **state}, meta


def _first_line(exc: BaseException) -> str:
    return (str(exc).strip().splitlines() or [type(exc).__name__])[0]


def _zip_members(zf: zipfile.ZipFile, path: Path) -> tuple[dict, dict, dict | None, dict]:
    """(policy weights, SB3 data JSON, kicklab metadata or None, kicklab's extra tensors)."""
    names = set(zf.namelist())
    if SB3_POLICY not in names:
        if SB3_DATA not in names:
            raise KicklabError(f"{path}: not a stable-baselines3 model (damaged, or no "
                               f"{SB3_DATA} and {SB3_POLICY} members)")
        raise NeedsTrust(f"{path} holds no {SB3_POLICY} weights")
    state = _weights(zf.read(SB3_POLICY), path)
    data = _json_member(zf, SB3_DATA, path) if SB3_DATA in names else {}
    meta = _json_member(zf, ZIP_META, path) if ZIP_META in names else None
    extra: dict[str, torch.Tensor] = {}
    if ZIP_TENSORS in names:
        try:
            extra = safetensors_load(zf.read(ZIP_TENSORS))
        except SafetensorError:
            raise KicklabError(f"{path}: its {ZIP_TENSORS} is damaged") from None
    return state, data, meta, extra


def _weights(raw: bytes, path: Path) -> dict[str, torch.Tensor]:
    """``policy.pth`` as a state dict of tensors, loaded with ``weights_only=True``."""
    try:
        state = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 -- whatever torch raises: one line naming the file
        if "unsupported global" in str(exc).lower():  # a class the weights loader refuses
            raise NeedsTrust(f"{path}: its {SB3_POLICY} holds Python objects, not only "
                             "weights") from None
        raise KicklabError(f"{path}: its {SB3_POLICY} is damaged ({_first_line(exc)})") from None
    if not isinstance(state, Mapping) or not all(
            isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in state.items()):
        raise KicklabError(f"{path}: its {SB3_POLICY} is not a state dict of tensors")
    return dict(state)


def _json_member(zf: zipfile.ZipFile, name: str, path: Path) -> dict:
    try:
        value = json.loads(zf.read(name))
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise KicklabError(f"{path}: its {name} member is not JSON") from None
    if not isinstance(value, dict):
        raise KicklabError(f"{path}: its {name} member is not a JSON object")
    return value


def _own_zip_meta(path: Path, state: Mapping[str, torch.Tensor], meta: dict) -> dict:
    """The metadata of a zip kicklab wrote, checked against its weights."""
    meta = _check_meta(meta, path)
    shapes = _actor_shapes(path, state)
    for key, value in shapes.items():
        if meta.get(key) != value:
            raise KicklabError(f"{path}: its {ZIP_META} says {key} = {meta.get(key)}, its "
                               f"{SB3_POLICY} {value}")
    return meta


def _actor_shapes(path: Path, state: Mapping[str, torch.Tensor]) -> dict[str, Any]:
    """obs_size, action_size and net_arch of an MlpPolicy's weights; anything else refused."""
    other = sorted(k for k in state if not k.startswith(MLP_PREFIXES))
    if other:
        raise KicklabError(f"{path}: its policy has weights kicklab does not play "
                           f"({', '.join(other[:3])}): only an SB3 MlpPolicy's actor plays")
    try:
        return _shape_meta(state)
    except KicklabError as exc:
        raise KicklabError(f"{path}: {exc}") from None


def _foreign_zip_meta(path: Path, state: Mapping[str, torch.Tensor], data: dict) -> dict:
    """Metadata for a zip SB3 wrote: what its weights and plain JSON fields say."""
    kwargs = data.get("policy_kwargs")
    kwargs = kwargs if isinstance(kwargs, dict) else {}
    if kwargs.get("squash_output") is True:
        raise KicklabError(f"{path}: its policy squashes actions (squash_output), which "
                           "kicklab does not play")
    extractor = str(kwargs.get("features_extractor_class", "FlattenExtractor"))
    if "FlattenExtractor" not in extractor:
        raise KicklabError(f"{path}: its policy uses the features extractor {extractor}; "
                           "kicklab plays an MlpPolicy (FlattenExtractor) only")
    shapes = _actor_shapes(path, state)
    for space, key in (("observation_space", "obs_size"), ("action_space", "action_size")):
        shape = data.get(space, {}).get("_shape") if isinstance(data.get(space), dict) else None
        if shape is not None and list(shape) != [shapes[key]]:
            raise KicklabError(f"{path}: its {space} has shape {shape}, its weights "
                               f"{shapes[key]} values")
    try:
        robot = robot_for_obs_size(shapes["obs_size"])
    except KicklabError as exc:
        raise KicklabError(f"{path}: {exc}") from None
    seed = data.get("seed")
    meta = {"name": path.stem, "robot": robot, "task": None, "action_map": None,
            "activation": _activation(kwargs, path), "command": f"converted from {path.name}",
            "seed": seed if isinstance(seed, int) else None}
    return _check_meta(_complete_meta(state, meta, normalised=False), path)


_ACTIVATION_CLASS = re.compile(r"\.(\w+)'>$")


def _activation(kwargs: Mapping[str, Any], path: Path) -> str:
    """The activation SB3's JSON names (``"<class 'torch.nn...Tanh'>"``); absent: tanh."""
    text = kwargs.get("activation_fn")
    if text is None:
        return "tanh"  # ActorCriticPolicy's default
    match = _ACTIVATION_CLASS.search(str(text))
    name = match.group(1).lower() if match else str(text)
    if name not in ("tanh", "relu"):
        raise KicklabError(f"{path}: its policy uses the activation {text!r}; kicklab plays "
                           "tanh and relu")
    return name


def _check_sizes(path: Path, meta: Mapping[str, Any]) -> None:
    """The kick's observation and action sizes must be its robot's (Tables I and II)."""
    spec = get_robot(str(meta["robot"]))
    want = {"obs_size": obs_size(spec), "action_size": 2 * len(spec.leg_joints)}
    for key, size in want.items():
        if meta[key] != size:
            raise KicklabError(f"{path}: {key.replace('_', ' ')} {meta[key]} does not fit robot "
                               f"{spec.name!r} ({size})")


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
