"""A kick with a reach correction: another kick's actions, moved for a ball lying far ahead.

A trained straight kick that meets the ball well from near starts can miss it from far
ones (BENCHMARKS.md, "The starts the straight kick misses").  A reach kick plays its
``base`` kick and, when the ball lies farther ahead of the torso than ``reach_ref`` at
the first learning cycle, adds ``gain * ramp`` to the angle half of each listed leg
joint's action on every cycle, with ``ramp = clip((ahead - reach_ref) / reach_span, 0, 1)``.
Nearer starts play the base kick unchanged.  File format (TOML)::

    name = "ppo-reach"
    robot = "naotoe"
    base = "../../trained/ppo-straight-1/kicks/update-01565.kick"   # or a bundled name
    reach_ref = 0.225     # m ahead of the torso where the correction starts
    reach_span = 0.05     # m over which it grows to the full gain
    made_by = "the command that found the gains"
    [gain]                # action units at the full ramp
    rle1 = 0.12

A relative ``base`` path is read from the file's folder.  ``kicklab train --init FILE``
clones a reach kick into the policy (starting from the base kick's weights when the base
is a trained kick), so PPO goes on from the corrected kick.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

from kicklab.errors import KicklabError
from kicklab.layout import ActionMap, obs_fields
from kicklab.robot import get_robot

#: the largest |gain| a reach file may give (action units; the action range is -1..1)
MAX_GAIN = 1.0
KEYS = {"name", "robot", "description", "made_by", "base", "reach_ref", "reach_span", "gain"}


class ReachKick:
    """``base``'s action plus a per-joint offset that grows with the ball's distance ahead."""

    def __init__(self, name: str, base, gains: dict[str, float], reach_ref: float,
                 reach_span: float, base_path: Path | None = None,
                 description: str = "") -> None:
        self.name, self.base, self.robot = name, base, base.robot
        self.reach_ref, self.reach_span = reach_ref, reach_span
        self.gains, self.base_path, self.description = dict(gains), base_path, description
        spec = get_robot(self.robot)
        self._ball_forward = obs_fields(spec)["ball"].start + 1  # torso frame: +y forward
        leg = [j.effector for j in spec.joints if j.group == "leg"]
        self._gain = np.zeros(2 * len(leg))
        for eff, g in self.gains.items():
            self._gain[2 * leg.index(eff)] = g
        self._offset = np.zeros_like(self._gain)

    def reset(self, actions: ActionMap) -> None:
        """Reset the base kick; the offset is set at the first learning cycle."""
        self.base.reset(actions)
        self._offset = np.zeros_like(self._gain)

    def ramp(self, obs: np.ndarray) -> float:
        """0 for a ball up to ``reach_ref`` ahead of the torso, 1 from ``reach_ref + span``."""
        ahead = float(obs[self._ball_forward])
        return float(np.clip((ahead - self.reach_ref) / self.reach_span, 0.0, 1.0))

    def act(self, obs: np.ndarray, cycle: int) -> np.ndarray:
        """The base kick's action plus the offset fixed from ``obs`` at cycle 0."""
        if cycle == 0:
            self._offset = self._gain * self.ramp(obs)
        action = self.base.act(obs, cycle)
        if not self._offset.any():
            return action
        return np.clip(action + self._offset, -1.0, 1.0).astype(np.asarray(action).dtype)


def is_reach_file(path: Path) -> bool:
    """True for a TOML kick file with a ``base`` key (a reach kick, not a keyframe kick)."""
    try:
        return "base" in tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False  # the keyframe reader reports the file's problem


def read_reach(path: Path, trust: bool = False) -> ReachKick:
    """The reach kick of ``path`` with its base kick loaded (``trust`` as in ``load_kick``)."""
    from kicklab.kicks import bundled_kicks, load_kick

    raw = tomllib.loads(path.read_text())
    unknown = set(raw) - KEYS
    if unknown:
        raise _fail(path, sorted(unknown)[0], f"unknown key; valid keys: {', '.join(sorted(KEYS))}")
    for key in ("name", "base", "reach_ref", "reach_span", "gain"):
        if key not in raw:
            raise _fail(path, key, "missing field")
    ref, span = _number(path, "reach_ref", raw["reach_ref"]), _number(path, "reach_span",
                                                                      raw["reach_span"])
    if not 0.0 < ref < 1.0 or not 0.0 < span < 1.0:
        raise _fail(path, "reach_ref", "reach_ref and reach_span must lie in 0..1 m")
    base_ref = str(raw["base"])
    base_file = path.parent / base_ref
    base_file = base_file if base_file.exists() else bundled_kicks().get(base_ref)
    if base_file is None:
        raise _fail(path, "base", f"{base_ref!r} is neither a file next to it nor a bundled kick")
    if base_file.suffix == ".toml" and is_reach_file(base_file):
        raise _fail(path, "base", f"{base_ref} is a reach kick itself; give a plain kick")
    base = load_kick(str(base_file), trust=trust)
    if "robot" in raw and str(raw["robot"]) != base.robot:
        raise _fail(path, "robot", f"{raw['robot']!r}, but the base kick is for {base.robot!r}")
    gains = _gains(path, raw["gain"], base.robot)
    return ReachKick(str(raw["name"]), base, gains, ref, span, base_file,
                     str(raw.get("description", "")))


def _gains(path: Path, raw, robot: str) -> dict[str, float]:
    if not isinstance(raw, dict) or not raw:
        raise _fail(path, "gain", "must be a table of leg joint = action units")
    leg = {j.effector for j in get_robot(robot).joints if j.group == "leg"}
    out = {}
    for eff, value in raw.items():
        if eff not in leg:
            raise _fail(path, f"gain.{eff}", f"not a leg joint of {robot}: "
                        f"{', '.join(sorted(leg))}")
        g = _number(path, f"gain.{eff}", value)
        if abs(g) > MAX_GAIN:
            raise _fail(path, f"gain.{eff}", f"{g} outside -{MAX_GAIN:g}..{MAX_GAIN:g}")
        out[eff] = g
    return out


def _number(path: Path, where: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(path, where, f"must be a number, got {value!r}")
    return float(value)


def _fail(path: Path, where: str, why: str) -> KicklabError:
    return KicklabError(f"{path}: {where}: {why}")
