"""Mirrored kick files (``kicklab mirror``): a left-leg kick written from a right-leg one.

Two formats, one per kind of source:

* a keyframe kick (TOML) becomes a TOML keyframe kick with every joint entry moved to its
  mirror joint and its angle and reach times the mirror table's sign (speeds as they are),
  and ``leg = "left"``: an ordinary keyframe file, readable and editable;
* a trained kick (``.kick``, or a trusted SB3 ``.zip``) becomes a ``.kick`` holding the
  source's tensors unchanged (its network, normaliser, base kick and command model: it
  plays without the source) and the source's metadata with its own ``name``, ``leg`` and a
  ``mirror`` entry: the source's name, file, leg and the command that wrote it.  Loading it
  (``load_kick``) builds the source kick and wraps it in ``kicklab.mirror.MirroredKick``.

Mirroring a mirrored file gives the original back: the same phases, or the same tensors and
metadata (the name aside).  A reach kick (a TOML on a base kick file) is not mirrored: mirror
the kick it was made from, or a kick file that carries it.
"""

from __future__ import annotations

import json
import tomllib
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from kicklab import atomic
from kicklab.errors import KicklabError
from kicklab.kickfile import (
    OBS_RMS_MEAN,
    OBS_RMS_VAR,
    normaliser_stats,
    read_kick_file,
    save_kick_file,
)
from kicklab.kicks import bundled_kicks, keyframe_from_raw, read_keyframe
from kicklab.kicks.carried import world_of
from kicklab.kicks.reach import is_reach_file
from kicklab.kicks.residual import BASE_PREFIX, CALIBRATION_PREFIX
from kicklab.mirror import MirroredKick, check_mirror_table, other_leg
from kicklab.robot import WORLD_VERSION, get_robot

MIRROR_KEY = "mirror"  #: the metadata entry of a mirrored trained kick
#: what a mirrored keyframe kick's description starts with (the source's follows)
MIRRORED = "Mirrored, left and right swapped: "


def as_filed(kick):
    """A kick loaded from a ``.kick`` file as the file means it: mirrored when its metadata
    has a ``mirror`` entry (the file's name and leg), else as it is."""
    meta = getattr(kick, "meta", {})
    if MIRROR_KEY not in meta:
        return kick
    return MirroredKick(kick, name=str(meta["name"]), leg=str(meta.get("leg", "left")))


# --- trained kicks -------------------------------------------------------------------------
def mirrored_meta(meta: dict[str, Any], name: str, source_file: str,
                  command: str) -> dict[str, Any]:
    """The metadata of the mirror of a trained kick with metadata ``meta``."""
    if MIRROR_KEY in meta:  # the mirror of a mirror: the original's metadata
        info = meta[MIRROR_KEY]
        out = {k: v for k, v in meta.items() if k not in (MIRROR_KEY, "leg")}
        if info.get("source_leg") is not None:
            out["leg"] = info["source_leg"]
        return {**out, "name": name}
    leg = meta.get("leg")
    entry = {"of": meta["name"], "file": source_file, "source_leg": leg, "command": command,
             "created": datetime.now(UTC).isoformat(timespec="seconds")}
    return {**meta, "name": name, "leg": other_leg(leg or "right"), MIRROR_KEY: entry}


def write_mirrored_kick(source: Path, out: Path, name: str, command: str,
                        trust: bool = False) -> None:
    """Write the mirror of the trained kick file ``source`` to ``out`` (a ``.kick``)."""
    tensors, meta = read_kick_file(source, trust=trust)
    check_mirror_table(get_robot(str(meta["robot"])))
    meta = {**meta, "world": world_of(meta)}  # where it was made, not this kicklab's default
    stored = (BASE_PREFIX, CALIBRATION_PREFIX)
    policy = {k: v for k, v in tensors.items()
              if not k.startswith(stored) and k not in (OBS_RMS_MEAN, OBS_RMS_VAR)}
    extra = {k: v for k, v in tensors.items() if k.startswith(stored)}
    save_kick_file(out, policy, mirrored_meta(meta, name, source.name, command),
                   obs_rms=normaliser_stats(tensors), extra=extra)


# --- keyframe kicks ------------------------------------------------------------------------
def mirrored_keyframe(raw: dict[str, Any], name: str, made_by: str) -> dict[str, Any]:
    """The parsed TOML of a keyframe kick's mirror image (``raw``: the source's, parsed)."""
    spec = get_robot(str(raw.get("robot")))
    check_mirror_table(spec)
    if world_of(raw) != WORLD_VERSION:
        raise KicklabError(f"keyframe kick {raw.get('name')!r} was made in world "
                           f"{world_of(raw)}: mirroring reads world {WORLD_VERSION}'s "
                           "joint signs; bring the file to this world first")
    phases = []
    for phase in raw.get("phase", []):
        joints = {}
        for eff, entry in dict(phase.get("joints", {})).items():
            if eff not in spec.mirror:
                raise KicklabError(f"keyframe kick {raw.get('name')!r}: unknown joint {eff!r}")
            other, sign = spec.mirror[eff]
            joints[other] = {k: (v * sign if k in ("angle", "reach") else v)
                             for k, v in dict(entry).items()}
        phases.append({**phase, "joints": joints})
    out = {k: v for k, v in raw.items() if k not in ("phase", "leg")}
    leg = other_leg(str(raw.get("leg", "right")))
    out.update(name=name, made_by=made_by, phase=phases)
    if "description" in raw:
        text = str(raw["description"])
        out["description"] = text[len(MIRRORED):] if text.startswith(MIRRORED) \
            else MIRRORED + text
    if leg != "right":
        out["leg"] = leg
    return out


def _toml_value(value: Any) -> str:
    """A TOML scalar or inline table."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML for {value!r}")


def keyframe_toml(raw: dict[str, Any], header: str = "") -> str:
    """TOML text of a keyframe kick (top-level fields, then one ``[[phase]]`` each)."""
    lines = [f"# {line}" for line in header.splitlines()]
    lines += [f"{k} = {_toml_value(v)}" for k, v in raw.items() if k != "phase"]
    for phase in raw.get("phase", []):
        lines += ["", "[[phase]]", f"cycles = {_toml_value(phase['cycles'])}"]
        lines += [f"joints.{eff} = {_toml_value(entry)}"
                  for eff, entry in phase.get("joints", {}).items()]
    return "\n".join(lines) + "\n"


def write_mirrored_keyframe(source: Path, out: Path, name: str, command: str) -> None:
    """Write the mirror of the keyframe TOML ``source`` to ``out`` (checked by reading it)."""
    read_keyframe(source)  # the source's own problems, named as the source's
    raw = tomllib.loads(source.read_text())
    mirror = mirrored_keyframe(raw, name, command)
    keyframe_from_raw(out, mirror)
    header = (f"The mirror image of {source.name} ({raw.get('name')!r}), written by "
              f"`{command}`:\nleft and right joints swapped, roll and yaw angles (and reach) "
              "negated by kicklab.robot's mirror table.")
    atomic.write_text(out, keyframe_toml(mirror, header))


# --- either ----------------------------------------------------------------------------------
def write_mirror(ref: str, out: Path, name: str | None, command: str,
                 trust: bool = False) -> Path:
    """Write the mirror of the kick ``ref`` (a bundled name or a file) to ``out``; returns
    the source file.  ``name`` defaults to ``out``'s stem."""
    bundled = bundled_kicks()
    source = bundled.get(ref) or Path(ref)
    if ref not in bundled and not source.is_file():
        raise KicklabError(f"unknown kick {ref!r}: not a file; bundled kicks: "
                           f"{', '.join(bundled)}")
    trained = source.suffix in (".kick", ".zip")
    want = ".kick" if trained else ".toml"
    if out.suffix != want:
        raise KicklabError(f"{out}: the mirror of a {'trained' if trained else 'keyframe'} "
                           f"kick is a {want} file")
    name = name or out.stem
    if trained:
        write_mirrored_kick(source, out, name, command, trust)
    elif is_reach_file(source):
        raise KicklabError(f"{source.name} is a reach kick on a base kick file: mirror the "
                           "kick it was made from, or a trained kick that carries it")
    else:
        write_mirrored_keyframe(source, out, name, command)
    return source
