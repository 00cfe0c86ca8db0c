"""Calibrated kicks: a multi-directional kick told what to aim for by a fitted inverse model.

A multi-directional kick is asked for a direction and a distance, but where its ball ends
also depends on where the ball lies at the trigger: the same command sends the ball 1.0-1.6 m
farther or shorter from one start to the next (docs/benchmarks/aiming.md, "Calibrating the
command").  Part of that is predictable from the first observation.  A ``CommandModel``
holds, for each command of a grid, a ridge regression from a few observed features (the
ball's position and velocity relative to the torso, the torso's tilt, the ball's angle) to
the ball's end point, with the spread left over and the command's fall rate.
``CalibratedKick`` asks the model, at the first learning cycle, which command's predicted
end scores best for the desired target, and plays its kick with that command in the
observation's direction and distance entries for the whole kick.  The kick itself is
unchanged.

The model is fitted from kicks played with every command of the grid on many start states
(``sample_commands``, ``fit_command_model``); ``kicklab calibrate`` (``kicklab.calibrate``)
does both and writes a kick file that carries the model (tensors under ``calibration/``, its
description in the metadata's ``calibration`` entry).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from kicklab import atomic
from kicklab.errors import KicklabError
from kicklab.kickfile import (
    OBS_RMS_MEAN,
    OBS_RMS_VAR,
    normaliser_stats,
    read_kick_file,
    save_kick_file,
)
from kicklab.kicks import bundled_kicks
from kicklab.kicks.carried import unwrap, world_of
from kicklab.kicks.residual import BASE_PREFIX, own_tensors
from kicklab.kicks.residual import CALIBRATION_PREFIX as PREFIX
from kicklab.layout import DISTANCE_SCALE, ActionMap, obs_fields, task_columns
from kicklab.rewards import MULTIDIR_WEIGHTS
from kicklab.robot import get_robot

FEATURES = ("ball", "up", "ball_angle")  #: observation fields the model reads at the trigger
TENSORS = ("commands", "mean", "scale", "weights", "spread", "falls")
SAMPLE_FIELDS = ("commands", "features", "ends", "fell", "rewards")
RIDGE = 1.0  #: ridge penalty on the standardised features' coefficients (not the intercept)


def feature_columns(robot: str, names: Sequence[str] = FEATURES) -> np.ndarray:
    """The observation indices of the model's features, in order."""
    fields = obs_fields(get_robot(robot))
    unknown = [n for n in names if n not in fields]
    if unknown:
        raise KicklabError(f"unknown observation field(s) {', '.join(unknown)} in a calibration")
    return np.concatenate([np.arange(fields[n].start, fields[n].start + fields[n].size)
                           for n in names])


def design(features: np.ndarray, mean: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Regression inputs of feature rows: 1, the standardised features and their squares."""
    z = (np.atleast_2d(features) - mean) / scale
    return np.column_stack([np.ones(len(z)), z, z ** 2])


def commanded(obs: np.ndarray, task: tuple[int, int], command: np.ndarray) -> np.ndarray:
    """A copy of ``obs`` asking for ``command`` (direction deg, distance m) at ``task``'s
    indices, in the observation's units (rad, tenths of 10 m)."""
    out = np.array(obs, copy=True)
    out[task[0]] = math.radians(command[0])
    out[task[1]] = command[1] * DISTANCE_SCALE
    return out


@dataclass(frozen=True)
class CommandModel:
    """Per command of a grid: ball end = design(features) @ weights, with the mean squared
    error left over (``spread``, m²) and the share of kicks that fell (``falls``)."""

    commands: np.ndarray  #: (C, 2): direction (deg, + = left), distance (m)
    mean: np.ndarray  #: (F,) feature means of the samples
    scale: np.ndarray  #: (F,) feature standard deviations of the samples
    weights: np.ndarray  #: (C, 1 + 2F, 2): coefficients of the end's x and y (kick frame, m)
    spread: np.ndarray  #: (C,) mean squared distance of the samples' ends from the prediction
    falls: np.ndarray  #: (C,) share of the command's sample kicks that fell
    fall_value: float  #: the mean reward of a fall among the samples

    def __post_init__(self) -> None:
        c, f = len(self.commands), len(self.mean)
        shapes = {"commands": (c, 2), "mean": (f,), "scale": (f,), "weights": (c, 1 + 2 * f, 2),
                  "spread": (c,), "falls": (c,)}
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise KicklabError(f"calibration {name} has shape {np.shape(getattr(self, name))}, "
                                   f"expected {shape}")

    def predict(self, features: np.ndarray) -> np.ndarray:
        """(C, 2): every command's predicted ball end for one feature row."""
        x = design(features, self.mean, self.scale)[0]
        return np.einsum("k,ckj->cj", x, self.weights)

    def scores(self, features: np.ndarray, direction: float, distance: float) -> np.ndarray:
        """(C,): every command's expected multidir reward for the target (direction rad,
        distance m): accuracy from the predicted end and the spread, falls at their mean."""
        target = np.array([distance * math.cos(direction), distance * math.sin(direction)])
        miss = np.sqrt(((self.predict(features) - target) ** 2).sum(1) + self.spread)
        standing = MULTIDIR_WEIGHTS["accuracy"] * (distance - miss) / distance
        return (1.0 - self.falls) * standing + self.falls * self.fall_value

    def choose(self, features: np.ndarray, direction: float, distance: float) -> np.ndarray:
        """The command (direction deg, distance m) that scores best for the target."""
        return self.commands[int(np.argmax(self.scores(features, direction, distance)))]

    def tensors(self) -> dict[str, torch.Tensor]:
        """The model as kick-file tensors (names under ``calibration/``)."""
        return {PREFIX + n: torch.from_numpy(np.array(getattr(self, n), dtype=np.float64))
                for n in TENSORS}

    @classmethod
    def from_tensors(cls, tensors: Mapping[str, torch.Tensor], info: Mapping[str, Any]):
        """The model a kick file stores (its tensors and metadata entry)."""
        try:
            arrays = {n: tensors[PREFIX + n].double().numpy().copy() for n in TENSORS}
            return cls(**arrays, fall_value=float(info["fall_value"]))
        except (KeyError, TypeError, ValueError) as e:
            raise KicklabError(f"the kick's calibration is damaged ({e!r})") from None


def fit_command_model(commands: np.ndarray, features: np.ndarray, ends: np.ndarray,
                      fell: np.ndarray, fall_rewards: np.ndarray,
                      ridge: float = RIDGE) -> CommandModel:
    """Fit one ridge regression per distinct command from sample kicks: ``commands`` (N, 2),
    ``features`` (N, F), ``ends`` (N, 2), ``fell`` (N,), ``fall_rewards`` (N,) (the reward of
    each sample as a fall; only the fallen samples' are used)."""
    commands, features, ends = (np.asarray(a, dtype=np.float64) for a in (commands, features, ends))
    fell = np.asarray(fell, dtype=bool)
    mean, scale = features.mean(0), features.std(0) + 1e-9
    grid = np.unique(commands, axis=0)
    weights, spread, falls = [], [], []
    for command in grid:
        mine = (commands == command).all(1)
        standing = mine & ~fell
        x = design(features[standing], mean, scale)
        if len(x) < x.shape[1]:
            raise KicklabError(f"command {command.tolist()}: {len(x)} standing samples, the model "
                               f"needs at least {x.shape[1]}: collect more seeds")
        penalty = ridge * np.eye(x.shape[1])
        penalty[0, 0] = 0.0
        w = np.linalg.solve(x.T @ x + penalty, x.T @ ends[standing])
        weights.append(w)
        spread.append(float(((ends[standing] - x @ w) ** 2).sum(1).mean()))
        falls.append(float(fell[mine].mean()))
    fall_value = float(np.mean(np.asarray(fall_rewards)[fell])) if fell.any() else 0.0
    return CommandModel(grid, mean, scale, np.array(weights), np.array(spread), np.array(falls),
                        fall_value)


class CalibratedKick:
    """A kick played with the command its ``CommandModel`` picks at the first cycle."""

    def __init__(self, kick, model: CommandModel, features: Sequence[str] = FEATURES) -> None:
        self.kick, self.model = kick, model
        self.name, self.robot = kick.name, kick.robot
        self.meta = getattr(kick, "meta", {})
        self._columns = feature_columns(kick.robot, features)
        if len(self._columns) != len(model.mean):
            raise KicklabError(f"calibration reads {len(model.mean)} features, the fields "
                               f"{', '.join(features)} hold {len(self._columns)}")
        self._task = task_columns(get_robot(kick.robot))
        self.command: np.ndarray | None = None  #: this kick's command (deg, m), set at cycle 0

    def reset(self, actions: ActionMap) -> None:
        """Start a new kick."""
        self.kick.reset(actions)
        self.command = None

    def act(self, obs: np.ndarray, cycle: int) -> np.ndarray:
        """The inner kick's action with the chosen command in the observation (chosen at
        cycle 0, from that cycle's observation)."""
        if cycle == 0 or self.command is None:
            direction, distance = float(obs[self._task[0]]), float(obs[self._task[1]])
            self.command = self.model.choose(np.asarray(obs)[self._columns], direction,
                                             distance / DISTANCE_SCALE)
        return self.kick.act(commanded(obs, self._task, self.command), cycle)


class CommandKick:
    """A kick played with one fixed command, whatever the env asks (for collecting samples)."""

    def __init__(self, kick, command: Sequence[float]) -> None:
        self.kick, self.command = kick, np.asarray(command, dtype=np.float64)
        self.name, self.robot = kick.name, kick.robot
        self._task = task_columns(get_robot(kick.robot))
        self.first_obs: np.ndarray | None = None  #: the observation at cycle 0 of the last kick

    def reset(self, actions: ActionMap) -> None:
        """Start a new kick."""
        self.kick.reset(actions)
        self.first_obs = None

    def act(self, obs: np.ndarray, cycle: int) -> np.ndarray:
        """The inner kick's action with this command in the observation."""
        if self.first_obs is None:
            self.first_obs = np.array(obs, copy=True)
        return self.kick.act(commanded(obs, self._task, self.command), cycle)


@dataclass
class CommandSamples:
    """Sample kicks for fitting: one row per (seed, command)."""

    commands: np.ndarray  #: (N, 2) direction deg, distance m
    features: np.ndarray  #: (N, F) the model's features at the first cycle
    ends: np.ndarray  #: (N, 2) ball end in the kick frame, m
    fell: np.ndarray  #: (N,) bool
    rewards: np.ndarray  #: (N,) the env's reward for the kick's own (random) target

    @classmethod
    def concat(cls, parts: Sequence[CommandSamples]) -> CommandSamples:
        """The rows of several sample sets, in order."""
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in SAMPLE_FIELDS))

    def save(self, path) -> None:
        """Write the samples to an ``.npz`` file atomically (plain arrays, no pickles)."""
        def write(tmp):
            with open(tmp, "wb") as f:
                np.savez(f, **{name: getattr(self, name) for name in SAMPLE_FIELDS})
        try:
            atomic.write_with(path, write)
        except OSError as e:
            raise KicklabError(f"cannot write samples {path}: {e.strerror or e}") from None

    @classmethod
    def load(cls, path) -> CommandSamples:
        """Samples written by ``save``."""
        try:
            with np.load(path, allow_pickle=False) as data:
                return cls(*(data[name] for name in SAMPLE_FIELDS))
        except (OSError, KeyError, ValueError) as e:
            raise KicklabError(f"cannot read samples {path}: {e}") from None

    def fit(self, ridge: float = RIDGE) -> CommandModel:
        """The command model of these samples."""
        return fit_command_model(self.commands, self.features, self.ends, self.fell, self.rewards,
                                 ridge)


def sample_commands(env, kick, seeds: Sequence[int], commands: Sequence[Sequence[float]],
                    features: Sequence[str] = FEATURES) -> CommandSamples:
    """Play ``kick`` in ``env`` on every seed with every command (direction deg, distance m);
    ``features`` name the observation fields recorded at the first cycle."""
    if isinstance(unwrap(kick), CalibratedKick):
        raise KicklabError(f"{kick.name} is calibrated already (it would override the commands); "
                           "sample the kick it calibrates")
    from kicklab.episodes import run_episode

    columns = feature_columns(kick.robot, features)
    rows: list[tuple] = []
    for seed in seeds:
        for command in commands:
            fixed = CommandKick(kick, command)
            r = run_episode(env, fixed, seed)
            rows.append((fixed.command, fixed.first_obs[columns], r.ball_end[:2], r.fell, r.reward))
    return CommandSamples(*(np.array([row[i] for row in rows], dtype=dt) for i, dt in
                            enumerate((np.float64, np.float64, np.float64, bool, np.float64))))


def write_calibrated(source, out, model: CommandModel, info: Mapping[str, Any],
                     features: Sequence[str] = FEATURES) -> None:
    """Write ``out``: the kick file ``source`` (bundled name or path) with ``model`` added
    (``info`` becomes the metadata's ``calibration`` entry, with the feature names)."""
    path = bundled_kicks().get(str(source)) or source
    tensors, meta = read_kick_file(path)
    if "calibration" in meta:
        raise KicklabError(f"{source} is calibrated already; calibrate the kick it calibrates "
                           f"({meta['calibration'].get('from')})")
    policy = {k: v for k, v in own_tensors(tensors).items() if k not in (OBS_RMS_MEAN, OBS_RMS_VAR)}
    base = {k: v for k, v in tensors.items() if k.startswith(BASE_PREFIX)}
    entry = {"features": list(features), "fall_value": model.fall_value, **info}
    meta = {**meta, "world": world_of(meta), "calibration": entry}  # the source's world
    save_kick_file(out, policy, meta, normaliser_stats(tensors), {**base, **model.tensors()})
