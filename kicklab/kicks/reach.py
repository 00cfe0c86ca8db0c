"""A kick with a reach correction: another kick's actions, moved for a ball lying far ahead.

A trained straight kick that meets the ball well from near starts can miss it from far ones
(docs/benchmarks/limits.md, "The starts the straight kick misses").  A reach kick plays its
``base`` kick and, when the ball lies farther ahead of the torso than ``reach_ref`` at the
first learning cycle, adds ``gain * ramp`` to the angle half of each listed leg joint's
action on every cycle, with ``ramp = clip((ahead - reach_ref) / reach_span, 0, 1)``.  Nearer
starts play the base kick unchanged.  File format (TOML)::

    name = "ppo-reach"
    robot = "naotoe"
    base = "../../trained/ppo-straight-1/kicks/update-01565.kick"   # or a bundled name
    reach_ref = 0.225     # m ahead of the torso where the correction starts
    reach_span = 0.05     # m over which it grows to the full gain
    made_by = "the command that found the gains"
    [gain]                # action units at the full ramp
    rle1 = 0.12

A reach kick may also aim (for the multi-directional task): ``[aim_left]`` and
``[aim_right]`` give the offsets at a desired direction of ``+aim_full`` and ``-aim_full``
degrees (scaled linearly towards 0 deg, capped at 1), ``[shorten]`` the offset at the
shortest of ``aim_distances`` (scaled linearly to 0 at the longest).  Each table is optional;
the reach fields (``reach_ref``, ``reach_span``, ``[gain]``) come all three or not at all, and
a file gives at least one table.  All offsets are fixed at the first learning cycle and add::

    aim_full = 45.0             # deg
    aim_distances = [3.0, 10.0] # m
    [aim_left]
    rle2 = 0.05
    [shorten]
    rle4_speed = -0.5           # a key ending in _speed moves the joint's max-speed entry
    "rle2@4-8" = 0.2            # @A-B: only on learning cycles A..B (0-based, inclusive)

On a residual base kick (a base residual policy on its own base), ``residual_distances =
[A, B]`` scales the residual by the desired distance: none of it below A m, all of it from B
m, linearly between (the base's base alone kicks shorter, so this controls the distance)::

    residual_distances = [5.6, 8.1]

Either field may instead give a curve, points ``[distance m, value]`` with increasing
distances, interpolated linearly and flat beyond its ends (values 0..1: the share of
``[shorten]`` for ``aim_distances``, of the residual for ``residual_distances``)::

    aim_distances = [[3.0, 0.9], [4.8, 0.3], [4.9, 0.7], [8.0, 0.0]]
    residual_distances = [[4.8, 0.0], [4.9, 1.0]]

A relative ``base`` path is read from the file's folder.  ``kicklab train --init FILE``
clones a reach kick into the policy (starting from the base kick's weights when the base
is a trained kick), so PPO goes on from the corrected kick.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kicklab.errors import KicklabError
from kicklab.kicks.carried import unwrap
from kicklab.kicks.residual import ResidualKick, combine
from kicklab.layout import DISTANCE_SCALE, ActionMap, obs_fields, task_columns
from kicklab.robot import get_robot
from kicklab.scenario import KICK_CYCLES

#: the largest |gain| a reach file may give (action units; the action range is -1..1)
MAX_GAIN = 1.0
SPEED_SUFFIX = "_speed"  #: ``rle4_speed`` names the max-speed entry of ``rle4``'s action
WINDOW_MARK = "@"  #: ``rle2@4-8``: the offset applies on learning cycles 4..8 only
REACH_KEYS = ("reach_ref", "reach_span", "gain")
AIM_TABLES = ("aim_left", "aim_right", "shorten")
#: a distance field: (lo, hi) in m, or a curve ((distance m, value 0..1), ...)
Spec = tuple[float, float] | tuple[tuple[float, float], ...]
KEYS = {"name", "robot", "description", "made_by", "world", "base", "aim_full", "aim_distances",
        "residual_distances", *REACH_KEYS, *AIM_TABLES}


@dataclass(frozen=True)
class Aim:
    """Offsets by the desired direction and distance (the multi-directional task's inputs)."""

    aim_left: dict[str, float] = field(default_factory=dict)   #: at +full_deg (left)
    aim_right: dict[str, float] = field(default_factory=dict)  #: at -full_deg (right)
    shorten: dict[str, float] = field(default_factory=dict)  #: at the shortest distance
    full_deg: float = 45.0
    #: (lo, hi): all of ``shorten`` at lo m desired, none from hi m; or a curve of points
    distances: Spec = (3.0, 10.0)
    #: (A, B): a residual base's residual scaled 0 below A m desired, 1 from B m; or a curve
    #: of points (None: 1 everywhere)
    residual: Spec | None = None

    def residual_scale(self, distance_m: float) -> float:
        """How much of a residual base kick's residual plays at this desired distance."""
        if self.residual is None:
            return 1.0
        return interpolate(self.residual, distance_m, (0.0, 1.0))

    def weights(self, direction_rad: float, distance_m: float) -> dict[str, float]:
        """How much of each table (by its name in AIM_TABLES) applies for this desired
        direction and distance."""
        turn = min(1.0, abs(math.degrees(direction_rad)) / self.full_deg)
        return {"aim_left": turn if direction_rad > 0 else 0.0,
                "aim_right": turn if direction_rad < 0 else 0.0,
                "shorten": interpolate(self.distances, distance_m, (1.0, 0.0))}


def is_curve(spec: Spec) -> bool:
    """True for a curve of (distance, value) points, False for a (lo, hi) pair."""
    return not isinstance(spec[0], (int, float))


def interpolate(spec: Spec, distance_m: float, ends: tuple[float, float]) -> float:
    """A distance field's value at ``distance_m``: a (lo, hi) pair takes ``ends`` at lo and
    hi, a curve its own points; linear between, flat beyond the ends."""
    points = spec if is_curve(spec) else ((spec[0], ends[0]), (spec[1], ends[1]))
    xs, ys = zip(*points)
    return float(np.interp(distance_m, xs, ys))


class ReachKick:
    """``base``'s action plus a per-joint offset that grows with the ball's distance ahead."""

    def __init__(self, name: str, base, gains: dict[str, float], reach_ref: float,
                 reach_span: float, base_path: Path | None = None,
                 description: str = "", aim: Aim | None = None) -> None:
        self.name, self.base, self.robot = name, base, base.robot
        self.reach_ref, self.reach_span = reach_ref, reach_span
        self.gains, self.base_path, self.description = dict(gains), base_path, description
        self.aim = aim or Aim()
        if self.aim.residual is not None and not isinstance(unwrap(base), ResidualKick):
            raise KicklabError(f"reach kick {name!r}: residual_distances needs a residual "
                               f"base kick, {base.name!r} is not one")
        if self.aim.residual is not None and unwrap(base) is not base:
            raise KicklabError(f"reach kick {name!r}: residual_distances scales its base's "
                               f"residual, and {base.name!r} was made in an older world: "
                               "give the reach file the base's world (no 'world' key)")
        aims = any(getattr(self.aim, t) for t in AIM_TABLES) or self.aim.residual is not None
        base_task = getattr(base, "meta", {}).get("task") or "straight"
        self.meta = {"name": name, "robot": self.robot,
                     "task": "multidir" if aims else base_task}  #: what the kick is for
        spec = get_robot(self.robot)
        self._ball_forward = obs_fields(spec)["ball"].start + 1  # torso frame: +y forward
        self._task = task_columns(spec)
        self._leg = [j.effector for j in spec.joints if j.group == "leg"]
        self._gain = self._vector(self.gains)
        self._aim = {t: self._vector(getattr(self.aim, t)) for t in AIM_TABLES}
        self._offset = np.zeros_like(self._gain)
        self._scale = 1.0

    def _vector(self, gains: dict[str, float]) -> np.ndarray:
        """Per-entry gains (``rle4`` angle, ``rle4_speed`` speed, ``rle2@4-8`` on cycles 4..8
        only) as an action offset per learning cycle (rows); gains on one entry add up."""
        out = np.zeros((KICK_CYCLES, 2 * len(self._leg)))
        for key, g in gains.items():
            eff, speed, cycles = split_entry(key)
            out[cycles, 2 * self._leg.index(eff) + speed] += g
        return out

    def reset(self, actions: ActionMap) -> None:
        """Reset the base kick; the offset is set at the first learning cycle."""
        self.base.reset(actions)
        self._offset, self._scale = np.zeros_like(self._gain), 1.0

    def ramp(self, obs: np.ndarray) -> float:
        """0 for a ball up to ``reach_ref`` ahead of the torso, 1 from ``reach_ref + span``."""
        ahead = float(obs[self._ball_forward])
        return float(np.clip((ahead - self.reach_ref) / self.reach_span, 0.0, 1.0))

    def desired(self, obs: np.ndarray) -> tuple[float, float]:
        """(direction rad, distance m) the task asks for in ``obs``."""
        return float(obs[self._task[0]]), float(obs[self._task[1]]) / DISTANCE_SCALE

    def offset(self, obs: np.ndarray) -> np.ndarray:
        """The action offset per learning cycle (rows) for a kick that starts from ``obs``."""
        out = self._gain * self.ramp(obs) if self.gains else np.zeros_like(self._gain)
        weights = self.aim.weights(*self.desired(obs))
        for key, w in weights.items():
            if w:
                out = out + w * self._aim[key]
        return out

    def base_action(self, obs: np.ndarray, cycle: int) -> np.ndarray:
        """The base kick's action, its residual scaled by ``residual_distances`` if given."""
        if self.aim.residual is None:
            return self.base.act(obs, cycle)
        base = self.base.base.act(obs, cycle)
        if self._scale == 0.0:  # no residual: skip its forward pass
            return combine(base, np.zeros_like(base))
        return combine(base, self._scale * self.base.policy.act(obs, cycle))

    def act(self, obs: np.ndarray, cycle: int) -> np.ndarray:
        """The base kick's action plus the offset fixed from ``obs`` at cycle 0."""
        if cycle == 0:
            self._offset = self.offset(obs)
            self._scale = self.aim.residual_scale(self.desired(obs)[1])
        action = self.base_action(obs, cycle)
        offset = self._offset[min(cycle, KICK_CYCLES - 1)]
        if not offset.any():
            return action
        return np.clip(action + offset, -1.0, 1.0).astype(np.asarray(action).dtype)


def split_entry(key: str) -> tuple[str, int, slice]:
    """(joint, 0, cycles) for a target-angle key like ``rle4``, (joint, 1, cycles) for
    ``rle4_speed``; cycles are all 18, or A..B for a key ending ``@A-B``.  A bad window is a
    ValueError."""
    key, mark, window = key.partition(WINDOW_MARK)
    cycles = slice(0, KICK_CYCLES)
    if mark:
        lo, dash, hi = window.partition("-")
        if not (dash and lo.isdigit() and hi.isdigit() and int(lo) <= int(hi) < KICK_CYCLES):
            raise ValueError(f"cycle window {window!r}: expected A-B with 0 <= A <= B <= "
                             f"{KICK_CYCLES - 1}")
        cycles = slice(int(lo), int(hi) + 1)
    if key.endswith(SPEED_SUFFIX):
        return key[: -len(SPEED_SUFFIX)], 1, cycles
    return key, 0, cycles


def is_reach_file(path: Path) -> bool:
    """True for a TOML kick file with a ``base`` key (a reach kick, not a keyframe kick)."""
    try:
        return "base" in tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False  # the keyframe reader reports the file's problem


def read_reach(path: Path, trust: bool = False) -> ReachKick:
    """The reach kick of ``path`` with its base kick loaded (``trust`` as in ``load_kick``)."""
    from kicklab.kicks import load_kick
    from kicklab.kicks.carried import world_of

    raw = tomllib.loads(path.read_text())
    base_file = base_file_of(path, raw)
    base = load_kick(str(base_file), trust=trust, world=world_of(raw))  # in the file's world
    return reach_from_raw(path, raw, base, base_file)


def base_file_of(path: Path, raw: dict) -> Path:
    """The base kick file a reach file names: next to it, or a bundled kick."""
    from kicklab.kicks import bundled_kicks

    _check_keys(path, raw)
    base_ref = str(raw["base"])
    base_file = path.parent / base_ref
    base_file = base_file if base_file.exists() else bundled_kicks().get(base_ref)
    if base_file is None:
        raise _fail(path, "base", f"{base_ref!r} is neither a file next to it nor a bundled kick")
    if base_file.suffix == ".toml" and is_reach_file(base_file):
        raise _fail(path, "base", f"{base_ref} is a reach kick itself; give a plain kick")
    return base_file


def _check_keys(path: Path, raw: dict) -> None:
    unknown = set(raw) - KEYS
    if unknown:
        raise _fail(path, sorted(unknown)[0], f"unknown key; valid keys: {', '.join(sorted(KEYS))}")
    for key in ("name", "base"):
        if key not in raw:
            raise _fail(path, key, "missing field")


def reach_from_raw(path: Path, raw: dict, base, base_file: Path | None = None) -> ReachKick:
    """The reach kick of a parsed reach file (named ``path`` in errors) on ``base``."""
    _check_keys(path, raw)
    ref, span = _reach_fields(path, raw)
    if "robot" in raw and str(raw["robot"]) != base.robot:
        raise _fail(path, "robot", f"{raw['robot']!r}, but the base kick is for {base.robot!r}")
    gains = _gains(path, "gain", raw["gain"], base.robot) if "gain" in raw else {}
    aim = _aim(path, raw, base.robot)
    if aim.residual is not None and not isinstance(unwrap(base), ResidualKick):
        raise _fail(path, "residual_distances", f"needs a residual base kick, {raw['base']} "
                    "is not one")
    return ReachKick(str(raw["name"]), base, gains, ref, span, base_file,
                     str(raw.get("description", "")), aim)


def _reach_fields(path: Path, raw: dict) -> tuple[float, float]:
    """(reach_ref, reach_span), checked; (0.5, 0.5) unused values when the file has no reach."""
    given = [k for k in REACH_KEYS if k in raw]
    if not given:
        if not any(t in raw for t in (*AIM_TABLES, "residual_distances")):
            raise _fail(path, "gain", "missing field: give the reach fields "
                        f"({', '.join(REACH_KEYS)}), an aim table ({', '.join(AIM_TABLES)}) "
                        "or residual_distances")
        return 0.5, 0.5
    for key in REACH_KEYS:
        if key not in raw:
            raise _fail(path, key, f"missing field (the reach fields {', '.join(REACH_KEYS)} "
                        "come together)")
    ref, span = _number(path, "reach_ref", raw["reach_ref"]), _number(path, "reach_span",
                                                                      raw["reach_span"])
    if not 0.0 < ref < 1.0 or not 0.0 < span < 1.0:
        raise _fail(path, "reach_ref", "reach_ref and reach_span must lie in 0..1 m")
    return ref, span


def _aim(path: Path, raw: dict, robot: str) -> Aim:
    """The aim tables of a reach file, checked."""
    full = _number(path, "aim_full", raw.get("aim_full", 45.0))
    if not 0.0 < full <= 90.0:
        raise _fail(path, "aim_full", f"{full} deg outside 0..90")
    spec = _distance_field(path, "aim_distances", raw.get("aim_distances", [3.0, 10.0]),
                           "shortest, longest", zero_ok=False)
    residual = None if "residual_distances" not in raw else _distance_field(
        path, "residual_distances", raw["residual_distances"], "none below, all from",
        zero_ok=True)
    tables = {t: _gains(path, t, raw[t], robot) if t in raw else {} for t in AIM_TABLES}
    return Aim(**tables, full_deg=full, distances=spec, residual=residual)


def _distance_field(path: Path, key: str, value, ends: str, zero_ok: bool) -> Spec:
    """A distance field, checked: a [lo, hi] pair in m (``ends`` names the two; lo may be 0
    with ``zero_ok``) or a curve."""
    if _looks_like_curve(value):
        return _curve(path, key, value)
    if not isinstance(value, list) or len(value) != 2:
        raise _fail(path, key, f"must be [{ends}] in m or a curve [[m, share], ...]")
    lo, hi = (_number(path, key, d) for d in value)
    if not (0.0 <= lo if zero_ok else 0.0 < lo) or not lo < hi:
        raise _fail(path, key, f"need 0 {'<=' if zero_ok else '<'} {ends.replace(', ', ' < ')}, "
                    f"got {value}")
    return lo, hi


def _looks_like_curve(value) -> bool:
    return isinstance(value, list) and any(isinstance(v, list) for v in value)


def _curve(path: Path, key: str, value: list) -> tuple[tuple[float, float], ...]:
    """A curve field: at least two [distance m, value 0..1] points, distances increasing."""
    if len(value) < 2 or not all(isinstance(p, list) and len(p) == 2 for p in value):
        raise _fail(path, key, "a curve is a list of at least two [distance m, value] points")
    points = tuple((_number(path, key, d), _number(path, key, v)) for d, v in value)
    xs = [d for d, _ in points]
    if xs[0] < 0.0 or any(b <= a for a, b in zip(xs, xs[1:])):
        raise _fail(path, key, f"curve distances must be >= 0 and increasing, got {xs}")
    if any(not 0.0 <= v <= 1.0 for _, v in points):
        raise _fail(path, key, f"curve values must lie in 0..1, got {[v for _, v in points]}")
    return points


def _gains(path: Path, table: str, raw, robot: str) -> dict[str, float]:
    if not isinstance(raw, dict) or not raw:
        raise _fail(path, table, "must be a table of leg joint = action units")
    leg = {j.effector for j in get_robot(robot).joints if j.group == "leg"}
    out = {}
    for eff, value in raw.items():
        try:
            joint = split_entry(eff)[0]
        except ValueError as e:
            raise _fail(path, f"{table}.{eff}", str(e)) from None
        if joint not in leg:
            raise _fail(path, f"{table}.{eff}", f"not a leg joint of {robot}: "
                        f"{', '.join(sorted(leg))}")
        g = _number(path, f"{table}.{eff}", value)
        if abs(g) > MAX_GAIN:
            raise _fail(path, f"{table}.{eff}", f"{g} outside -{MAX_GAIN:g}..{MAX_GAIN:g}")
        out[eff] = g
    return out


def _number(path: Path, where: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(path, where, f"must be a number, got {value!r}")
    return float(value)


def _fail(path: Path, where: str, why: str) -> KicklabError:
    return KicklabError(f"{path}: {where}: {why}")
