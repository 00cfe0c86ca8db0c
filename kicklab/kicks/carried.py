"""Kicks made in an older world, played in this one exactly as they moved there.

Before world version 2 (``kicklab.robot.WORLD_VERSION``) kicklab mirrored the left hip
roll and ankle roll axes (lle2, lle6), and before version 3 the left shoulder roll, elbow
yaw and elbow roll axes (lae2, lae3, lae4), where SimSpark gives both sides the same axis;
their limits were already SimSpark's numbers.  So an old angle a of such a joint is the
physical rotation -a of the newer world (``CHANGED``).  ``CarriedKick`` wraps an old kick:
it shows it the observation it would have seen (those joints' angles and rates negated),
and turns its action's target angle for the leg joints among them into the new angle of
the same rotation (decode with the env's action map, negate, encode; a target beyond the
new range is clipped to it).  Speeds and every other joint pass unchanged.

A kick file says which world it was made in (``world`` in a ``.kick``'s metadata or a
TOML kick's top level; absent = 1).  Each file is carried as a whole where it is loaded;
what a file packs inside it (a residual kick's base) is in that file's world, and a base it
names (a reach kick's) is carried into that world first.  The change is its own inverse,
so the same wrapper carries a world-2 base into a world-1 file.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch

from kicklab.errors import KicklabError
from kicklab.layout import LIMIT_MARGIN, ActionMap, obs_fields
from kicklab.robot import WORLD_VERSION, get_robot

#: per world version, the left joints whose axis changed from the world before it
CHANGED = {2: ("lle2", "lle6"), 3: ("lae2", "lae3", "lae4")}
#: the joints whose axis changed from world 1 to world 2 (the leg joints a kick acts on)
CARRIED = CHANGED[2]


def changed_joints(made_in: int, played_in: int = WORLD_VERSION) -> tuple[str, ...]:
    """The joints whose angle changes sign between worlds ``made_in`` and ``played_in``."""
    low, high = sorted((made_in, played_in))
    return tuple(j for w in range(low + 1, high + 1) for j in CHANGED.get(w, ()))


def world_of(meta: Mapping[str, Any]) -> int:
    """The world version a kick file (its metadata, or a TOML kick's top level) was made in;
    one it cannot be is a ``KicklabError``."""
    world = meta.get("world", 1)
    if not isinstance(world, int) or isinstance(world, bool) or not 1 <= world <= WORLD_VERSION:
        raise KicklabError(f"kick {meta.get('name', '?')!r}: world = {world!r}: this kicklab "
                           f"knows worlds 1..{WORLD_VERSION}")
    return world


def carried_columns(robot: str, joints: tuple[str, ...] = CARRIED) -> tuple[list[int], list[int]]:
    """(observation columns, leg-joint indices in action order) of ``joints``: each joint's
    angle and its rate in Table I's leg or arm field."""
    spec = get_robot(robot)
    cols, picks = [], []
    for group, name in (("leg", "legs"), ("arm", "arms")):
        names = [j.effector for j in spec.joints if j.group == group]
        field = obs_fields(spec)[name]
        ks = [names.index(e) for e in joints if e in names]
        cols += [field.start + k for k in ks] + [field.start + len(names) + k for k in ks]
        if group == "leg":
            picks = ks
    return cols, picks


class CarriedKick:
    """A kick played in the other world than it was made in (see the module docstring)."""

    def __init__(self, kick, joints: tuple[str, ...] = CARRIED) -> None:
        self.inner, self.joints = kick, tuple(joints)
        self.name, self.robot = kick.name, kick.robot
        self.meta = {**getattr(kick, "meta", {}), "carried": True}
        self._obs_cols, self._legs = carried_columns(kick.robot, self.joints)
        self._map: ActionMap | None = None

    def __getattr__(self, name: str):
        """Everything else is the wrapped kick's (its base, command model, ...)."""
        if name in ("inner", "joints"):  # not set yet (unpickling): no recursion
            raise AttributeError(name)
        return getattr(self.inner, name)

    def reset(self, actions: ActionMap) -> None:
        """Start a kick with the env's action map."""
        self._map = actions
        self.inner.reset(actions)

    def act(self, obs: np.ndarray, cycle: int) -> np.ndarray:
        """The wrapped kick's action for its own world's view of ``obs``, in this world."""
        seen = np.array(obs, copy=True)
        seen[self._obs_cols] = -seen[self._obs_cols]
        action = np.array(self.inner.act(seen, cycle), dtype=np.float32, copy=True)
        return carry_action(action, self._map, self._legs)


def carry_action(action: np.ndarray, actions: ActionMap, legs: list[int]) -> np.ndarray:
    """``action`` with the target angles of leg joints ``legs`` (action order) turned into
    the other world's: the same rotation, negated angle, clipped to the range."""
    angles, speeds = actions.decode(action)
    angles[legs] = -angles[legs]
    carried = actions.encode(angles, speeds)
    out = action.copy()
    for k in legs:
        out[2 * k] = carried[2 * k]
    return out


def carry(kick, made_in: int, played_in: int = WORLD_VERSION):
    """``kick``, made in world ``made_in``, as it plays in world ``played_in`` (this one, or
    the world of the kick file that loads it as its base): wrapped if some joint's axis
    differs between them (the change is its own inverse, so a newer base of an older file
    is carried back)."""
    joints = changed_joints(made_in, played_in)
    return CarriedKick(kick, joints) if joints else kick


def unwrap(kick):
    """The kick inside a ``CarriedKick`` (any other kick as it is): what it is made of."""
    return kick.inner if isinstance(kick, CarriedKick) else kick


def residual_base(kick):
    """The base of a residual kick (carried with it if the kick is), else the kick itself:
    what a residual run from ``kick`` adds to."""
    from kicklab.kicks.residual import ResidualKick

    if isinstance(kick, CarriedKick) and isinstance(kick.inner, ResidualKick):
        return CarriedKick(kick.inner.base, kick.joints)
    return kick.base if isinstance(kick, ResidualKick) else kick


def _carry_rows(robot: str, joints: tuple[str, ...] = CARRIED) -> dict[int, float]:
    """Linear stand-in for ``carry_action`` when an old network starts a run here: per
    action row, the factor that is exact for a weight shift onto the left leg."""
    spec = get_robot(robot)
    legs = spec.leg_joints
    scale = {}
    for k in carried_columns(robot, joints)[1]:
        j = legs[k]
        low, high = -j.lower - LIMIT_MARGIN, j.upper - LIMIT_MARGIN  # start pose: 0
        scale[2 * k] = -(high / low if j.effector == "lle2" else low / high)
    return scale


def carry_weights(tensors: dict[str, torch.Tensor], robot: str,
                  made_in: int = 1) -> dict[str, torch.Tensor]:
    """A kick file's policy tensors, made in world ``made_in``, re-expressed for this world
    to start training from: the changed joints' observation columns negated (first layers
    and normaliser mean: exact), the leg angle outputs among them negated and scaled
    (``_carry_rows``: exact for a left weight shift)."""
    joints = changed_joints(made_in)
    cols, _ = carried_columns(robot, joints)
    out = {k: v.clone() for k, v in tensors.items()}
    for name, value in out.items():
        if name.endswith((".policy_net.0.weight", ".value_net.0.weight")):
            value[:, cols] = -value[:, cols]
        elif name.startswith("obs_rms") and name.endswith("mean"):
            value[cols] = -value[cols]
    for row, factor in _carry_rows(robot, joints).items():
        for name in ("action_net.weight", "action_net.bias"):
            key = next((k for k in out if k.endswith(name)), None)
            if key is not None:
                out[key][row] = out[key][row] * factor
    return out
