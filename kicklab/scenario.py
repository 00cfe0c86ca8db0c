"""The paper's training scenario (section IV-D) around one kick.

reset: beam into a rectangle behind the ball, a few init cycles in the stand
pose, step in place for about 1 s, then wait for the trigger: the right
foot's force first reappearing after >= 5 cycles without force.  kick: 18
learning cycles driven from outside.  finish: step in place until 88 cycles
after the trigger (stop early on a fall), then the ball's end, 8 s later.

With ``leg = "left"`` the whole walk-in is the mirror image (``kicklab.mirror``): the
start rectangle's y negated, the stand pose and the stepping mirrored, the trigger on the
left foot.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from kicklab import ball as ballmodel
from kicklab.agent import AngleAgent
from kicklab.gait import GaitParams, stand_pose, step_in_place_table
from kicklab.mirror import LEGS, mirror_pose
from kicklab.rewards import STABLE_CYCLES
from kicklab.sensors import Percept
from kicklab.world import CYCLE, World, WorldSnapshot

KICK_CYCLES = 18
RECOVERIES = ("step", "stand")


@dataclass(frozen=True)
class ScenarioParams:
    """Where the robot starts and how the episode around the kick runs."""

    #: robot torso start relative to the ball, x range (m): behind the ball
    start_x: tuple[float, float] = (-0.28, -0.15)
    #: robot torso start relative to the ball, y range (m): ball ahead of the right foot
    #: (negated for the left leg)
    start_y: tuple[float, float] = (0.005, 0.105)
    init_cycles: int = 10
    step_cycles: int = 50  #: stepping in place before the trigger may fire (~1 s)
    max_wait_cycles: int = 100  #: give up on a trigger after this many more cycles
    air_cycles: int = 5  #: right foot off the ground at least this long before the trigger
    kick_cycles: int = KICK_CYCLES
    stable_cycles: int = STABLE_CYCLES
    rollout_seconds: float = 8.0  #: the ball end is where the ball is this long after the end
    ball_end: str = "predict"  #: "predict" (drag law once rolling) or "simulate"
    fall_up_z: float = 0.5  #: fallen when the torso's up vector z drops below this
    fall_height: float = 0.22  #: ... or the torso centre below this height, m
    #: after the kick: "step" in place (the paper) or "stand" still in the stand pose
    recovery: str = "step"
    #: the kicking leg: "right" (the paper) or "left" (the mirror image of the right's
    #: walk-in: start y negated, stand pose and stepping mirrored, left-foot trigger)
    leg: str = "right"

    def __post_init__(self) -> None:
        if self.recovery not in RECOVERIES:
            raise ValueError(f"recovery must be one of {', '.join(RECOVERIES)}, "
                             f"got {self.recovery!r}")
        if self.leg not in LEGS:
            raise ValueError(f"leg must be one of {', '.join(LEGS)}, got {self.leg!r}")


@dataclass
class CycleInfo:
    """What a per-cycle hook sees: the world after one 20 ms cycle."""

    cycle: int
    phase: str  # "init" | "step" | "kick" | "recover" | "rollout"
    world: World
    ball_pos: np.ndarray
    trigger_cycle: int | None


@dataclass(frozen=True)
class ScenarioSnapshot:
    """A ``KickScenario`` state: the world snapshot plus the scenario's counters."""

    world: WorldSnapshot
    cycle: int
    trigger_cycle: int | None
    ball_start: np.ndarray
    percept: Percept | None


class KickScenario:
    """Runs the cycles around a kick in one world."""

    def __init__(self, world: World, params: ScenarioParams | None = None,
                 gait: GaitParams | None = None) -> None:
        self.world = world
        self.params = params or ScenarioParams()
        self.agent = AngleAgent(world)
        self.stand = stand_pose(world.spec, gait)
        self.gait = step_in_place_table(world.spec, gait)
        left = self.params.leg == "left"
        if left:
            self.stand, self.gait = mirror_pose(world.spec, self.stand), \
                mirror_pose(world.spec, self.gait)
        self.right_sensors = [s.name for s in world.spec.force_sensors if s.name.startswith("r")]
        #: the kicking foot's force sensors (the trigger's)
        self.kick_sensors = [s.name for s in world.spec.force_sensors
                             if s.name.startswith("l" if left else "r")]
        self.hook: Callable[[CycleInfo], None] | None = None
        self.percept: Percept | None = None
        self.cycle = 0
        self.trigger_cycle: int | None = None
        self.ball_start = np.zeros(2)
        self.start_offset = np.zeros(2)  #: where the torso was beamed, relative to the ball

    # --- phases ------------------------------------------------------------------------
    def reset(self, rng: np.random.Generator, start=None) -> bool:
        """Beam, init, step in place until the trigger; False if it fell or never triggered.

        ``start`` (x, y) fixes the torso's start relative to the ball; by default it is
        drawn from the start rectangle (the draw is made either way, so a fixed start
        leaves the rest of the episode's random stream as it was)."""
        p, w = self.params, self.world
        self.cycle, self.trigger_cycle = 0, None
        w.set_pose(self.stand)
        drawn = np.array([rng.uniform(*p.start_x), rng.uniform(*p.start_y)])
        if p.leg == "left":
            drawn[1] = -drawn[1]
        self.start_offset = drawn if start is None else np.array(start, dtype=float)
        w.beam(*self.start_offset, 0.0)
        w.place_ball(0.0, 0.0)
        self.ball_start = np.zeros(2)
        self.percept = self._advance("init", None)
        for _ in range(p.init_cycles - 1):
            self._step(self.stand, "init")
        return self._step_until_trigger()

    def _step_until_trigger(self) -> bool:
        p, air = self.params, 0
        for k in range(p.step_cycles + p.max_wait_cycles):
            self._step(self.gait[k % len(self.gait)], "step")
            if self.fallen():
                return False
            touching = self.kicking_force() > 0.0
            if touching and air >= p.air_cycles and k >= p.step_cycles:
                self.trigger_cycle = self.cycle
                return True
            air = 0 if touching else air + 1
        return False

    def kick_cycle(self, targets: np.ndarray, speeds: np.ndarray | None) -> Percept:
        """One learning cycle with these full-body targets (rad) and speeds (rad/s)."""
        return self._step(targets, "kick", speeds)

    def recover(self) -> int:
        """Step in place until 88 cycles after the trigger or a fall; the stable cycles."""
        p = self.params
        k = 0
        while self.cycles_since_trigger() < p.stable_cycles:
            if self.fallen():
                return self.cycles_since_trigger()
            self._step(self._recovery_pose(k), "recover")
            k += 1
        return p.stable_cycles if not self.fallen() else self.cycles_since_trigger()

    def _recovery_pose(self, k: int) -> np.ndarray:
        """The targets of the k-th cycle after the kick."""
        return self.stand if self.params.recovery == "stand" else self.gait[k % len(self.gait)]

    def ball_end(self) -> np.ndarray:
        """Ball position (x, y) ``rollout_seconds`` after now, predicted or simulated."""
        p = self.params
        left, k = int(round(p.rollout_seconds / CYCLE)), 0
        while left > 0:
            pos, vel, spin = self.world.ball_state()
            if p.ball_end == "predict" and ballmodel.is_rolling_on_ground(
                    pos, vel, spin, self.world.physics.ball.radius):
                return pos[:2] + ballmodel.predict_rest_offset(vel[:2], left * CYCLE)
            self._step(self._recovery_pose(k), "rollout")  # go on as in the recovery
            left, k = left - 1, k + 1
        return self.world.ball_state()[0][:2]

    # --- saved states --------------------------------------------------------------------
    def snapshot(self) -> ScenarioSnapshot:
        """Save the world and the scenario's counters (e.g. at the trigger)."""
        return ScenarioSnapshot(self.world.snapshot(), self.cycle, self.trigger_cycle,
                                self.ball_start.copy(), self.percept)

    def restore(self, snap: ScenarioSnapshot) -> None:
        """Return to a ``snapshot``; what follows repeats the original run exactly."""
        self.world.restore(snap.world)
        self.cycle, self.trigger_cycle = snap.cycle, snap.trigger_cycle
        self.ball_start, self.percept = snap.ball_start.copy(), snap.percept

    # --- helpers -------------------------------------------------------------------------
    def _step(self, targets: np.ndarray, phase: str,
              speeds: np.ndarray | None = None) -> Percept:
        self.agent.act(self.percept, targets, speeds)
        return self._advance(phase, speeds)

    def _advance(self, phase: str, _speeds) -> Percept:
        self.percept = self.world.cycle()
        self.cycle += 1
        if self.hook is not None:
            ball = self.world.ball_state()[0]
            self.hook(CycleInfo(self.cycle, phase, self.world, ball, self.trigger_cycle))
        return self.percept

    def right_force(self) -> float:
        """Vertical force on the right foot and toe, N."""
        return sum(self.percept.force(n) for n in self.right_sensors)

    def kicking_force(self) -> float:
        """Vertical force on the kicking foot and toe, N (the trigger watches it)."""
        return sum(self.percept.force(n) for n in self.kick_sensors)

    def cycles_since_trigger(self) -> int:
        """Cycles run since the trigger (0 before it)."""
        return 0 if self.trigger_cycle is None else self.cycle - self.trigger_cycle

    def fallen(self) -> bool:
        """True when the torso is tilted past ``fall_up_z`` or too low."""
        height, up_z = self.world.torso_height_and_up_z()
        return up_z < self.params.fall_up_z or height < self.params.fall_height

    def kick_frame(self, xy: np.ndarray) -> np.ndarray:
        """A world point relative to the ball's start (the robot faces +x at the beam)."""
        return np.asarray(xy) - self.ball_start


def direction_deg(xy: np.ndarray) -> float:
    """Direction of a displacement, degrees, + = to the left of +x."""
    return math.degrees(math.atan2(xy[1], xy[0]))
