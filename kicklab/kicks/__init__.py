"""Kicks: anything that acts during the 18 learning cycles of the kick env, and their files.

A ``Kick`` sees the env's observation each learning cycle and returns an action in the
env's action space.  ``load_kick(ref, robot)`` takes a bundled name or a path and reads
every kick-file format: keyframe TOML (``kicklab.kicks.keyframe``), reach and aim TOML
(``kicklab.kicks.reach``), trained ``.kick`` files and SB3 ``.zip`` models
(``kicklab.kicks.policy``), mirrored kicks (``kicklab.kicks.mirrored``).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Protocol

import numpy as np

from kicklab.errors import KicklabError
from kicklab.kicks.keyframe import (  # noqa: F401 -- the kick formats, re-exported
    REACH_LIMIT,
    KeyframeKick,
    Phase,
    keyframe_from_raw,
    read_keyframe,
)
from kicklab.layout import ActionMap
from kicklab.paths import data_path
from kicklab.robot import WORLD_VERSION, get_robot


class Kick(Protocol):
    """Acts for the learning cycles of one kick."""

    name: str
    robot: str

    def reset(self, actions: ActionMap) -> None:
        """Start a new kick; ``actions`` is the env's action map."""

    def act(self, obs: np.ndarray, cycle: int) -> np.ndarray:
        """The action for learning cycle ``cycle`` (0-based) given the observation."""


NOISE_ON = ("all", "angles", "speeds")


class NoisyKick:
    """A kick whose actions get Gaussian noise of std ``std`` (as PPO explores).

    ``on`` picks the action entries that get it: "all", "angles" (the target-angle
    entries, even indices) or "speeds" (the max-speed entries, odd indices).
    """

    def __init__(self, kick: Kick, std: float, seed: int | list[int], on: str = "all") -> None:
        if on not in NOISE_ON:
            raise KicklabError(f"noise on {on!r}: choose one of {', '.join(NOISE_ON)}")
        self.kick, self.std, self.on = kick, float(std), on
        self.name, self.robot = kick.name, kick.robot
        self.rng = np.random.default_rng(seed)

    def reset(self, actions: ActionMap) -> None:
        """Start a new kick (the noise stream goes on)."""
        self.kick.reset(actions)

    def act(self, obs: np.ndarray, cycle: int) -> np.ndarray:
        """The kick's action plus noise, clipped to [-1, 1]."""
        a = self.kick.act(obs, cycle)
        noise = self.rng.normal(0.0, self.std, a.shape)
        if self.on != "all":
            noise[(1 if self.on == "angles" else 0)::2] = 0.0
        return np.clip(a + noise, -1.0, 1.0)


#: the farthest the ball's offset from ``reach_ref`` moves a reach joint (m, either way)


def bundled_kicks() -> dict[str, Path]:
    """Bundled kick name -> file: keyframe kicks (``.toml``) and trained kicks (``.kick``)."""
    folder = data_path("kicks")
    return {p.stem: p for p in [*sorted(folder.glob("*.toml")), *sorted(folder.glob("*.kick"))]}


def toml_world(path: Path) -> int:
    """The world version a TOML kick file was made in (its ``world``; absent = 1)."""
    from kicklab.kicks.carried import world_of

    return world_of(tomllib.loads(Path(path).read_text()))


def kick_task(kick: Kick) -> str:
    """The task a kick was made for: "multidir" or "straight" (a keyframe kick's)."""
    return getattr(kick, "meta", {}).get("task") or "straight"


def load_kick(ref: str, robot: str | None = None, trust: bool = False,
              world: int = WORLD_VERSION) -> Kick:
    """A bundled kick by name or a kick file by path; checks it is for ``robot``.

    ``.kick`` files are trained kicks (``PolicyKick``); an SB3 ``.zip`` is read
    only with ``trust=True``, since loading it unpickles Python objects.  A file made
    in an older world than ``world`` (this one, unless a kick file of another world
    loads it as its base) is carried into it (``kicklab.kicks.carried``).
    """
    bundled = bundled_kicks()
    path = bundled.get(ref) or Path(ref)
    if ref not in bundled and not path.exists():
        raise KicklabError(f"unknown kick {ref!r}: not a file; bundled kicks: "
                           f"{', '.join(bundled) or '(none)'}")
    if path.suffix in (".kick", ".zip"):
        from kicklab.kicks.mirrored import as_filed
        from kicklab.kicks.policy import PolicyKick  # torch is imported for trained kicks only

        kick = as_filed(PolicyKick.from_file(path, trust=trust, world=world))
    else:
        from kicklab.kicks.carried import carry
        from kicklab.kicks.reach import is_reach_file, read_reach

        kick = read_reach(path, trust) if is_reach_file(path) else read_keyframe(path)
        kick = carry(kick, toml_world(path), world)
    if robot is not None and kick.robot != get_robot(robot).name:
        raise KicklabError(f"kick {kick.name!r} is for robot {kick.robot!r}, not {robot!r}")
    return kick
