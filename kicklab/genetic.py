"""The genetic baseline's search space: a keyframe kick as a point of the unit cube.

A genetic kick (the paper's reference [3], section V-D) is a few keyframes, each a target
angle and a speed for every leg joint and a duration in cycles, played open loop in the
kick's 18 learning cycles.  ``Genome`` maps a vector ``x`` in [0, 1]^n to those keyframes
(angles across each joint's range, speeds across ``MIN_SPEED``..the joint's motor limit,
durations across 1..``MAX_CYCLES``) and back, and writes a keyframe TOML file that every
kicklab command reads.  Durations that add up to more than the kick's cycles are shortened,
the longest first, so every point of the cube is a valid kick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kicklab.errors import KicklabError
from kicklab.gait import stand_pose
from kicklab.kicks.keyframe import KeyframeKick, Phase
from kicklab.robot import WORLD_VERSION, Joint, get_robot
from kicklab.scenario import KICK_CYCLES

MIN_SPEED = 0.2  #: rad/s: the slowest a keyframe may move a joint
MAX_CYCLES = 8  #: the longest keyframe, cycles
START_SPEED = 3.0  #: rad/s: the speed of a keyframe made from the stand pose
START_CYCLES = (3, 5, 6, 4)  #: the durations of keyframes made from the stand pose


@dataclass(frozen=True)
class Keyframe:
    """One keyframe: angles (rad) and speeds (rad/s) in the genome's joint order."""

    cycles: int
    angles: np.ndarray
    speeds: np.ndarray


class Genome:
    """The keyframes of one robot's leg joints as a vector of the unit cube.

    ``x`` holds, per keyframe, each joint's angle, then each joint's speed, then the
    keyframe's duration."""

    def __init__(self, robot: str, keyframes: int = 4) -> None:
        self.robot = get_robot(robot).name
        self.keyframes = keyframes
        self.joints: tuple[Joint, ...] = get_robot(robot).leg_joints
        self._lo = np.array([j.lower for j in self.joints])
        self._hi = np.array([j.upper for j in self.joints])
        self._top = np.array([j.max_speed for j in self.joints])

    @property
    def per_keyframe(self) -> int:
        """Numbers per keyframe: an angle and a speed per joint, and a duration."""
        return 2 * len(self.joints) + 1

    @property
    def size(self) -> int:
        """The length of a genome vector."""
        return self.keyframes * self.per_keyframe

    # --- vector <-> keyframes -------------------------------------------------------------
    def decode(self, x: np.ndarray) -> list[Keyframe]:
        """The keyframes of ``x`` (clipped to the cube); durations fit the kick's cycles."""
        x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        if x.shape != (self.size,):
            raise ValueError(f"a genome of {self.robot} has {self.size} numbers, got {x.shape}")
        n, out = len(self.joints), []
        for k in range(self.keyframes):
            part = x[k * self.per_keyframe:(k + 1) * self.per_keyframe]
            angles = self._lo + part[:n] * (self._hi - self._lo)
            speeds = MIN_SPEED + part[n:2 * n] * (self._top - MIN_SPEED)
            cycles = 1 + int(round(part[2 * n] * (MAX_CYCLES - 1)))
            out.append(Keyframe(cycles, angles, speeds))
        return fit_cycles(out)

    def encode(self, keyframes: list[Keyframe]) -> np.ndarray:
        """The vector of ``keyframes`` (angles and speeds clipped to their ranges)."""
        if len(keyframes) != self.keyframes:
            raise ValueError(f"{len(keyframes)} keyframes; the genome has {self.keyframes}")
        parts = []
        for f in keyframes:
            a = (np.clip(f.angles, self._lo, self._hi) - self._lo) / (self._hi - self._lo)
            s = (np.clip(f.speeds, MIN_SPEED, self._top) - MIN_SPEED) / (self._top - MIN_SPEED)
            c = (min(max(f.cycles, 1), MAX_CYCLES) - 1) / (MAX_CYCLES - 1)
            parts += [a, s, [c]]
        return np.concatenate(parts)

    # --- starting points ------------------------------------------------------------------
    def from_stand(self) -> np.ndarray:
        """Every keyframe the stand pose at ``START_SPEED``: the search from nothing."""
        spec = get_robot(self.robot)
        pose = stand_pose(spec)
        angles = np.array([pose[spec.joints.index(j)] for j in self.joints])
        speeds = np.minimum(START_SPEED, self._top)
        cycles = [START_CYCLES[k % len(START_CYCLES)] for k in range(self.keyframes)]
        return self.encode(fit_cycles([Keyframe(c, angles, speeds) for c in cycles]))

    def from_kick(self, kick: KeyframeKick, label: str) -> tuple[np.ndarray, list[str]]:
        """The vector of a keyframe kick file's phases (each joint's angle and speed carried
        from the phase before, the first from the stand pose); notes on what was changed."""
        if kick.robot != self.robot:
            raise KicklabError(f"--init {label}: a kick for {kick.robot}, the run is for "
                               f"{self.robot}")
        if len(kick.phases) > self.keyframes:
            raise KicklabError(f"--init {label}: {len(kick.phases)} phases; the genetic kick "
                               f"has {self.keyframes} keyframes (--set keyframes="
                               f"{len(kick.phases)})")
        frames, notes = self._carried(kick.phases), []
        if any(p.reach for p in kick.phases):
            notes.append("its reach entries are left out (a genetic kick is fixed)")
        while len(frames) < self.keyframes:  # pad with the last pose held one cycle
            frames.append(Keyframe(1, frames[-1].angles, frames[-1].speeds))
        clipped = self._outside(frames)
        if clipped:
            notes.append(f"speeds below {MIN_SPEED} rad/s raised to it ({', '.join(clipped)})")
        return self.encode(fit_cycles(frames)), notes

    def _carried(self, phases: list[Phase]) -> list[Keyframe]:
        spec = get_robot(self.robot)
        pose = stand_pose(spec)
        angles = np.array([pose[spec.joints.index(j)] for j in self.joints])
        speeds = self._top.copy()
        frames = []
        for p in phases:
            angles, speeds = angles.copy(), speeds.copy()
            for i, j in enumerate(self.joints):
                angles[i] = p.angles.get(j.effector, angles[i])
                speeds[i] = p.speeds.get(j.effector, speeds[i])
            frames.append(Keyframe(p.cycles, angles, speeds))
        return frames

    def _outside(self, frames: list[Keyframe]) -> list[str]:
        """The joints whose speed lies below the genome's range somewhere."""
        return sorted({j.effector for f in frames for j, s in zip(self.joints, f.speeds)
                       if s < MIN_SPEED})

    # --- the kick file ----------------------------------------------------------------------
    def to_toml(self, x: np.ndarray, name: str = "genetic", made_by: str = "",
                description: str = "") -> str:
        """The keyframe TOML file of ``x``: every leg joint in every keyframe."""
        lines = ["# A genetic keyframe kick: CMA-ES over the angles, speeds and durations of",
                 "# its keyframes (kicklab train --algo cmaes). Angles in degrees (SimSpark",
                 "# signs), speeds in rad/s.",
                 f"name = {_quoted(name)}", f'robot = "{self.robot}"',
                 f"world = {WORLD_VERSION}",
                 f"description = {_quoted(description or 'CMA-ES keyframe kick')}",
                 f"made_by = {_quoted(made_by)}"]
        for k, f in enumerate(self.decode(x)):
            lines += ["", f"[[phase]]  # keyframe {k + 1}", f"cycles = {f.cycles}"]
            lines += [f"joints.{j.effector} = {{ angle = {_degrees(a, j)}, speed = "
                      f"{min(s, j.max_speed):.4f} }}"
                      for j, a, s in zip(self.joints, f.angles, f.speeds)]
        return "\n".join(lines) + "\n"


def fit_cycles(frames: list[Keyframe], total: int = KICK_CYCLES) -> list[Keyframe]:
    """``frames`` with the longest durations shortened until they last at most ``total``."""
    cycles = [f.cycles for f in frames]
    if len(cycles) > total:
        raise ValueError(f"{len(cycles)} keyframes do not fit {total} cycles")
    while sum(cycles) > total:
        cycles[int(np.argmax(cycles))] -= 1
    return [Keyframe(c, f.angles, f.speeds) for c, f in zip(cycles, frames)]


def _degrees(angle: float, joint: Joint) -> str:
    """The angle in degrees, rounded inside the joint's range."""
    deg = round(math.degrees(angle), 3)
    return f"{min(max(deg, joint.lower_deg), joint.upper_deg):.3f}"


def _quoted(text: str) -> str:
    """A TOML basic string."""
    import json

    return json.dumps(text)
