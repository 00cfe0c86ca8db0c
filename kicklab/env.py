"""The kick environment (gymnasium): one step = one 20 ms learning cycle of the kick.

``reset`` runs the scenario up to the trigger (or, with ``start_state_uses > 1``,
restores a saved trigger state: ``kicklab.startbank``) and returns the first
observation; each of the 18 ``step`` calls applies one action; the last step
(or a fall) runs the recovery, predicts the ball end and pays the end reward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import gymnasium as gym
import numpy as np

from kicklab.errors import KicklabError
from kicklab.layout import ActionMap, ObservationBuilder, obs_fields
from kicklab.mirror import check_leg
from kicklab.rewards import (
    MULTIDIR_WEIGHTS,
    STRAIGHT_DIRECTION,
    STRAIGHT_DISTANCE,
    STRAIGHT_WEIGHTS,
    credit_on_fall,
    multidir_terms,
    straight_terms,
    total,
)
from kicklab.robot import get_robot
from kicklab.scenario import KickScenario, ScenarioParams, direction_deg
from kicklab.startbank import StartBank
from kicklab.world import CYCLE, PhysicsSettings, World

TASKS = ("straight", "multidir")
MAX_RESET_TRIES = 20


class NoKickTrigger(RuntimeError):
    """Every walk-in of a reset fell or never reached a kick trigger (e.g. a start on the
    ball)."""


@dataclass(frozen=True)
class TaskParams:
    """Desired direction (deg, + = left) and distance (m) ranges of a task."""

    name: str = "straight"
    directions: tuple[float, float] = (-45.0, 45.0)
    distances: tuple[float, float] = (3.0, 10.0)
    weights: dict[str, float] = field(default_factory=dict)

    def sample(self, rng: np.random.Generator) -> tuple[float, float]:
        """(direction rad, distance m) for one episode."""
        if self.name == "straight":
            return STRAIGHT_DIRECTION, STRAIGHT_DISTANCE
        return math.radians(rng.uniform(*self.directions)), float(rng.uniform(*self.distances))

    def reward_weights(self) -> dict[str, float]:
        """The weights of this task's reward terms."""
        base = STRAIGHT_WEIGHTS if self.name == "straight" else MULTIDIR_WEIGHTS
        return {**base, **self.weights}


def check_task(name: str) -> str:
    """The task name, or a KicklabError listing the valid ones."""
    if name not in TASKS:
        raise KicklabError(f"unknown task {name!r}; valid tasks: {', '.join(TASKS)}")
    return name


class KickEnv(gym.Env):
    """Gymnasium env of the paper's kick: Table I observations, Table II actions."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, robot: str = "naotoe", task: str = "straight",
                 action_map: str = "centered", scenario: ScenarioParams | None = None,
                 physics: PhysicsSettings | None = None, directions=(-45.0, 45.0),
                 distances=(3.0, 10.0), reward_weights: dict[str, float] | None = None,
                 with_field: bool = False, render_mode: str | None = None,
                 start_state_uses: int = 1, fall_credit: float = 1.0,
                 leg: str | None = None) -> None:
        self.spec_robot = get_robot(robot)
        if leg is not None:  # the kicking leg, over the scenario's (kicklab.mirror)
            scenario = replace(scenario or ScenarioParams(), leg=check_leg(leg))
        self.task = TaskParams(check_task(task), tuple(directions), tuple(distances),
                               dict(reward_weights or {}))
        self.world = World(self.spec_robot, physics, with_field=with_field or bool(render_mode))
        self.scenario = KickScenario(self.world, scenario)
        #: with start_state_uses > 1, saved trigger states serve that many resets each
        self.bank = StartBank(self.scenario, start_state_uses) if start_state_uses > 1 else None
        self._unseeded_resets, self._start_key = 0, 0
        self.obs_builder = ObservationBuilder(self.spec_robot)
        self.actions = ActionMap(self.spec_robot, self.scenario.stand, action_map)
        self.fields = obs_fields(self.spec_robot)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (self.obs_builder.size,),
                                                np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.actions.size,), np.float32)
        self.render_mode = render_mode
        self._renderer = None
        #: share of the distance/accuracy terms kept when the robot falls (1 = the paper's reward)
        self.fall_credit = float(fall_credit)
        self._counter = 0
        self._desired = (0.0, 0.0)
        self._done = True

    def desired_target(self) -> tuple[float, float, float, float]:
        """(ball start x, y in the world, desired direction deg, desired distance m) of the
        episode: where the multi-directional task asks the ball to go."""
        x0, y0 = (float(v) for v in self.scenario.ball_start)
        return x0, y0, math.degrees(self._desired[0]), float(self._desired[1])

    # --- gymnasium API -----------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Run the scenario to the trigger; the first learning observation and info.

        ``options`` may fix the episode: ``"start"`` (x, y), the torso's start relative to
        the ball (m), instead of a draw from the start rectangle; ``"desired"`` (direction
        deg, distance m) of a multi-directional task instead of a draw from its ranges."""
        super().reset(seed=seed)
        options = options or {}
        start = options.get("start")
        if self.bank is None:
            self._walk_in(self.np_random, resample=True, start=start)
        elif start is not None:
            raise ValueError("a fixed start needs an env without a start-state bank")
        else:
            key = self._bank_key(seed)
            self._desired = self.task.sample(self.np_random)
            self.bank.start(key, lambda rng: self._walk_in(rng, resample=False))
        if options.get("desired") is not None and self.task.name == "multidir":
            direction_deg, distance = options["desired"]
            self._desired = (math.radians(float(direction_deg)), float(distance))
        self.obs_builder.reset()
        self._counter, self._done = 0, False
        self.world.guard.clear()  # the kick starts: from here every cycle must be physical
        return self._get_obs(), {"desired_direction_deg": math.degrees(self._desired[0]),
                                 "desired_distance": self._desired[1]}

    def step(self, action):
        """One learning cycle; reward only at the end (18 cycles or a fall)."""
        if self._done:
            raise RuntimeError("step() called on a finished episode; call reset()")
        angles, speeds = self.actions.decode(action)
        targets = self.scenario.stand.copy()
        targets[self.actions.index] = angles
        all_speeds = self.world.motors.max_speed.copy()
        all_speeds[self.actions.index] = speeds
        self.scenario.kick_cycle(targets, all_speeds)
        self._counter += 1
        fell = self.scenario.fallen()
        if fell or self._counter >= self.scenario.params.kick_cycles:
            return self._finish()
        return self._get_obs(), 0.0, False, False, {}

    def render(self):
        """An RGB frame of the world (``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from kicklab.render import Renderer

            self._renderer = Renderer(self.world)
        return self._renderer.frame()

    def close(self) -> None:
        """Release the physics client; safe to call twice."""
        if self.bank is not None and not self.world.closed:
            self.bank.clear()
        self.world.close()

    # --- internals -------------------------------------------------------------------------
    def _walk_in(self, rng: np.random.Generator, resample: bool, start=None) -> None:
        """Run the scenario to a trigger, retrying; ``resample`` redraws the task each try;
        ``start`` fixes the torso's start relative to the ball."""
        for _ in range(MAX_RESET_TRIES):
            if resample:
                self._desired = self.task.sample(self.np_random)
            if self.scenario.reset(rng, start):
                return
        raise NoKickTrigger("the scenario never reached a kick trigger")

    def _bank_key(self, seed: int | None) -> int:
        """The walk-in of this reset: seeds ``k * uses .. k * uses + uses - 1`` share walk-in k;
        unseeded resets draw a new one from ``np_random`` every ``uses`` resets."""
        uses = self.bank.uses
        if seed is not None:
            self._unseeded_resets = 0
            return seed // uses
        if self._unseeded_resets % uses == 0:
            self._start_key = int(self.np_random.integers(2 ** 62, 2 ** 63 - 1))
        self._unseeded_resets += 1
        return self._start_key

    def _get_obs(self) -> np.ndarray:
        direction, distance = self._desired
        counter = self._counter / self.scenario.params.kick_cycles
        return self.obs_builder.build(self.scenario.percept, counter, direction, distance, CYCLE)

    def _finish(self):
        stable = self.scenario.recover()
        end = self.scenario.kick_frame(self.scenario.ball_end())
        fell = stable < self.scenario.params.stable_cycles
        terms = credit_on_fall(self._terms(end, stable), fell, self.fall_credit)
        invalid = self.world.guard.reason
        if invalid is not None:  # a glitch pays nothing, whatever the terms say
            terms = dict.fromkeys(terms, 0.0)
        reward = total(terms, self.task.reward_weights())
        self._done = True
        info = {"reward_terms": terms, "distance": float(np.hypot(*end)),
                "invalid": invalid,
                "direction_deg": direction_deg(end),
                "fell": fell,
                "stable_cycles": stable, "ball_end": end,
                "desired_direction_deg": math.degrees(self._desired[0]),
                "desired_distance": self._desired[1]}
        return self._get_obs(), reward, True, False, info

    def _terms(self, end: np.ndarray, stable: int) -> dict[str, float]:
        if self.task.name == "straight":
            return straight_terms(tuple(end), stable)
        return multidir_terms(tuple(end), *self._desired, stable)


def make_env(robot: str = "naotoe", task: str = "straight", with_field: bool = False,
             **kwargs) -> KickEnv:
    """A KickEnv; unknown robot or task names raise KicklabError listing the valid ones.

    (Training a residual kick wraps it with the base kick: ``kicklab.training.training_env``.)"""
    return KickEnv(robot=robot, task=task, with_field=with_field, **kwargs)


def with_scenario(params: ScenarioParams | None = None, **changes) -> ScenarioParams:
    """ScenarioParams with some fields changed (e.g. ``start_x=(-0.2, -0.2)``)."""
    return replace(params or ScenarioParams(), **changes)

