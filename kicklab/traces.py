"""Joint angles over one kick episode: which joints moved how, and when the ball was hit.

``trace_joints`` plays one scenario of a kick as the evaluation engine does (its env and
kick, the same action noise: the same episode) with a per-cycle hook that reads the
chosen joints' true angles from the world, and returns them over the cycles around the kick
with the cycle the ball first moved (its contact with the foot).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from kicklab.episodes import EpisodeResult
from kicklab.errors import KicklabError
from kicklab.evaluation import EngineSettings, KickInfo, Scenario
from kicklab.robot import get_robot
from kicklab.scenario import KICK_CYCLES, CycleInfo

#: the ball has been hit once it is this far (m) from where it lay at the trigger
CONTACT_MOVE = 0.002
#: cycles shown before the trigger and after the learning cycles
BEFORE, AFTER = 10, 20


@dataclass
class JointTrace:
    """Joint angles (deg) per cycle, counted from the kick's trigger: cycle k (1..18) is the
    world after the k-th learning cycle, 0 the trigger cycle, negative ones the stepping."""

    label: str
    seed: int
    joints: tuple[str, ...]
    cycles: np.ndarray  #: cycles since the trigger
    angles_deg: np.ndarray  #: (cycles, joints)
    contact_cycle: int | None  #: first cycle (since the trigger) the ball had moved; None: missed
    result: EpisodeResult
    kick_cycles: int = KICK_CYCLES


def effectors(robot: str) -> list[str]:
    """The effector (joint) names of ``robot``, in spec order."""
    return [j.effector for j in get_robot(robot).joints]


def parse_joints(values: Iterable[str], robot: str) -> tuple[str, ...]:
    """Joint names from repeated and comma-separated values, checked against ``robot``."""
    names = [n.strip() for v in values for n in v.split(",") if n.strip()]
    known = effectors(robot)
    unknown = [n for n in names if n not in known]
    if unknown or not names:
        raise KicklabError(f"unknown joint {', '.join(unknown) or '(none given)'} for robot "
                           f"{robot}; valid: {', '.join(known)}")
    return tuple(dict.fromkeys(names))


class _Recorder:
    """A per-cycle hook that keeps the chosen joints' angles and the ball position."""

    def __init__(self, indices: list[int]) -> None:
        self.indices = indices
        self.cycles: list[int] = []
        self.angles: list[np.ndarray] = []
        self.balls: list[np.ndarray] = []
        self.trigger: int | None = None

    def __call__(self, info: CycleInfo) -> None:
        if info.phase == "rollout":
            return
        if info.trigger_cycle is not None:
            self.trigger = info.trigger_cycle
        self.cycles.append(info.cycle)
        self.angles.append(np.degrees(info.world.joint_angles()[self.indices]))
        self.balls.append(np.asarray(info.ball_pos[:2], dtype=float))

    def window(self) -> tuple[np.ndarray, np.ndarray, int | None]:
        """(cycles since trigger, angles, contact cycle) from BEFORE to AFTER the kick."""
        if self.trigger is None:
            return np.zeros(0), np.zeros((0, len(self.indices))), None
        since = np.array(self.cycles) - self.trigger
        keep = (since >= -BEFORE) & (since < KICK_CYCLES + AFTER)
        at_trigger = self.balls[int(np.flatnonzero(since == 0)[0])]
        moved = [int(s) for s, b in zip(since, self.balls)
                 if s > 0 and np.linalg.norm(b - at_trigger) > CONTACT_MOVE]
        return since[keep], np.array(self.angles)[keep], (moved[0] if moved else None)


def trace_joints(info: KickInfo, scenario: Scenario, joints: tuple[str, ...],
                 settings: EngineSettings | None = None, label: str | None = None
                 ) -> JointTrace:
    """Play ``scenario`` with ``info``'s kick and record ``joints`` (effector names)."""
    from kicklab.evaluation import Player, Trial  # the engine's episode, exactly

    settings = settings or EngineSettings(workers=1)
    recorder = _Recorder([effectors(info.robot).index(j) for j in joints])
    player = Player(settings.noise)
    try:
        result = player.play(Trial(info, scenario, settings.env_kwargs), on_cycle=recorder)
    finally:
        player.close()
    cycles, angles, contact = recorder.window()
    return JointTrace(label or info.ref, scenario.seed, tuple(joints), cycles, angles, contact,
                      result)
