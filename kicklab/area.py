"""Kickable-area maps: how well a kick does from each torso start around the ball.

A map plays a kick over a grid of torso starts relative to the ball (x behind the ball, y
lateral, m; the training rectangle is ``ScenarioParams``' ``start_x`` x ``start_y``) and keeps,
per cell, the mean reward, falls per 100 kicks and the mean distance.  A cell *passes* when
its mean reward reaches the threshold; the kickable area is the passing cells' count times
the cell area, and the part of it inside the training rectangle is the passing cells'
overlap with it.

With the noise off an episode from a fixed start is the same whatever its seed, so the
kicks of one cell start at points spread over the cell: a single kick per cell starts at
the cell's centre, more start at uniform draws within the cell, each from its own seed
(the same draws whatever the number of workers).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace

import numpy as np

from kicklab.atomic import write_text
from kicklab.episodes import EpisodeResult
from kicklab.errors import KicklabError
from kicklab.evaluation import (
    HELD_OUT_SEED,
    EngineSettings,
    Evaluation,
    KickInfo,
    Scenario,
    evaluate,
    start_grid,
)
from kicklab.kickstats import summarise
from kicklab.ranges import parse_range

#: the default grid: covers the training rectangle with a cell or more to spare on each side
DEFAULT_X = "-0.34:-0.09:0.025"
DEFAULT_Y = "-0.045:0.155:0.025"
DEFAULT_KICKS_PER_CELL = 4
#: the default threshold: half the best cell's mean reward
DEFAULT_THRESHOLD = "50%"
#: salt of a kick's start draw within its cell (with the episode's seed)
JITTER_KEY = 0x63656C6C


# --- parsing ---------------------------------------------------------------------------------
def parse_cells(text: str, name: str = "range") -> tuple[tuple[float, ...], float]:
    """(cell centres, cell size) of ``"A:B:STEP"``: ``A, A + STEP, ...`` up to ``B``; a
    ``KicklabError`` naming ``name`` unless ``A`` <= ``B`` and ``STEP`` > 0."""
    if str(text).count(":") != 2:
        raise KicklabError(f"{name} {text!r}: give A:B:STEP in m (STEP is the cell size), "
                           "e.g. -0.3:-0.1:0.025")
    values = parse_range(text, name)
    return values, float(str(text).split(":")[2])


def default_y(leg: str = "right") -> str:
    """The default y range: ``DEFAULT_Y``, negated for a left-leg kick (its mirror image)."""
    if leg != "left":
        return DEFAULT_Y
    a, b, step = DEFAULT_Y.split(":")
    return f"{-float(b):g}:{-float(a):g}:{step}"


@dataclass(frozen=True)
class Threshold:
    """A cell passes when its mean reward reaches ``value`` (``share``: a fraction of the
    best cell's mean reward of the map it is resolved on)."""

    value: float
    share: bool = False

    def resolve(self, best: float) -> float:
        """The reward a cell must reach, given the best cell's mean reward."""
        return self.value * best if self.share else self.value

    def describe(self) -> str:
        """The threshold as the user gives it (``50%`` or ``3.5``)."""
        return f"{self.value * 100:g}%" if self.share else f"{self.value:g}"


def parse_threshold(text: str) -> Threshold:
    """``"P%"`` (P % of the best cell's mean reward, 0 < P <= 100) or an absolute reward."""
    text = str(text).strip()
    share = text.endswith("%")
    try:
        value = float(text[:-1] if share else text)
    except ValueError:
        raise KicklabError(f"threshold {text!r}: give a reward (e.g. 3.5) or a share of the "
                           "best cell's (e.g. 50%)") from None
    if not math.isfinite(value) or (share and not 0 < value <= 100):
        raise KicklabError(f"threshold {text!r}: a share must be in (0, 100] %")
    return Threshold(value / 100 if share else value, share)


# --- the grid --------------------------------------------------------------------------------
@dataclass(frozen=True)
class AreaGrid:
    """Cell centres of torso starts (x, y relative to the ball, m) and kicks per cell."""

    xs: tuple[float, ...]
    ys: tuple[float, ...]
    per_cell: int = DEFAULT_KICKS_PER_CELL
    step_x: float = 0.0  #: cell width, m (0: taken from ``xs``)
    step_y: float = 0.0  #: cell height, m (0: taken from ``ys``)
    first_seed: int = HELD_OUT_SEED

    def __post_init__(self) -> None:
        if self.per_cell < 1:
            raise KicklabError(f"kicks per cell must be >= 1, got {self.per_cell}")
        if not self.xs or not self.ys:
            raise KicklabError("the grid needs at least one x and one y")
        object.__setattr__(self, "step_x", self.step_x or _step(self.xs))
        object.__setattr__(self, "step_y", self.step_y or _step(self.ys))

    @classmethod
    def parse(cls, x: str = DEFAULT_X, y: str = DEFAULT_Y,
              per_cell: int = DEFAULT_KICKS_PER_CELL, first_seed: int = HELD_OUT_SEED) -> AreaGrid:
        """The grid of two ``A:B:STEP`` ranges (their steps are the cell size)."""
        (xs, step_x), (ys, step_y) = parse_cells(x, "x range"), parse_cells(y, "y range")
        return cls(xs, ys, per_cell, step_x, step_y, first_seed)

    @property
    def cells(self) -> list[tuple[float, float]]:
        """Cell centres in scenario order (x outer, y inner)."""
        return [(x, y) for x in self.xs for y in self.ys]

    @property
    def cell_area_cm2(self) -> float:
        """The area of one cell, cm^2."""
        return self.step_x * self.step_y * 1e4

    @property
    def kicks(self) -> int:
        """Episodes the grid plays."""
        return len(self.xs) * len(self.ys) * self.per_cell

    def scenarios(self) -> list[Scenario]:
        """``per_cell`` scenarios per cell, cells in ``cells`` order, starts spread over each
        cell (its centre when one kick per cell)."""
        out = start_grid(self.xs, self.ys, self.per_cell, self.first_seed)
        return out if self.per_cell == 1 else [self._jittered(s) for s in out]

    def _jittered(self, s: Scenario) -> Scenario:
        """``s`` with its start drawn uniformly within its cell (from its seed)."""
        rng = np.random.default_rng([s.seed, JITTER_KEY])
        dx, dy = rng.uniform(-0.5, 0.5, 2) * (self.step_x, self.step_y)
        return replace(s, start=(s.start[0] + float(dx), s.start[1] + float(dy)))

    def as_dict(self) -> dict:
        """The grid as JSON values."""
        return {"x": list(self.xs), "y": list(self.ys), "step_x_m": self.step_x,
                "step_y_m": self.step_y, "kicks_per_cell": self.per_cell,
                "cell_area_cm2": self.cell_area_cm2, "cells": len(self.cells),
                "first_seed": self.first_seed}


def _step(values: Sequence[float]) -> float:
    """The spacing of evenly spaced values (one value: a 1 cm cell)."""
    return float(values[1] - values[0]) if len(values) > 1 else 0.01


def training_rectangle(leg: str = "right") -> tuple[tuple[float, float], tuple[float, float]]:
    """((x min, x max), (y min, y max)) of the training starts, m (y negated for a left-leg
    kick, whose walk-in is the mirror image)."""
    from kicklab.scenario import ScenarioParams  # the physics loads only when a map is made

    p = ScenarioParams()
    y0, y1 = p.start_y
    return tuple(p.start_x), ((-y1, -y0) if leg == "left" else (y0, y1))


# --- cells and areas -------------------------------------------------------------------------
@dataclass(frozen=True)
class CellStats:
    """One cell's figures over its valid kicks (nan when none was valid: the walk-in never
    reached a kick trigger from there, or the physics guard rejected every kick)."""

    x: float
    y: float
    kicks: int
    valid: int
    reward_mean: float
    falls_per_100: float
    distance_mean: float


def cell_stats(grid: AreaGrid, results: Sequence[EpisodeResult | None],
               multidir: bool = False) -> list[CellStats]:
    """Per cell of ``grid``, the figures of its block of ``results`` (scenario order; None:
    not played)."""
    out = []
    for i, (x, y) in enumerate(grid.cells):
        block = [r for r in results[i * grid.per_cell:(i + 1) * grid.per_cell] if r is not None]
        s = summarise(block, multidir)
        out.append(CellStats(x, y, s.kicks, s.valid, s.reward_mean, s.falls_per_100,
                             s.distance_mean))
    return out


@dataclass
class AreaMap:
    """A kick's cells over a grid."""

    kick: KickInfo
    grid: AreaGrid
    cells: list[CellStats]
    interrupted: bool = False

    @property
    def leg(self) -> str:
        """The kicking leg (a left-leg kick's training rectangle is the mirror image)."""
        return getattr(self.kick, "leg", "right")

    @property
    def rectangle(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The training rectangle of this kick's leg."""
        return training_rectangle(self.leg)

    def rewards(self) -> np.ndarray:
        """Mean reward per cell as an (len(xs), len(ys)) array."""
        return self._array("reward_mean")

    def falls(self) -> np.ndarray:
        """Falls per 100 kicks per cell as an (len(xs), len(ys)) array."""
        return self._array("falls_per_100")

    def _array(self, name: str) -> np.ndarray:
        values = [getattr(c, name) for c in self.cells]
        return np.array(values, dtype=float).reshape(len(self.grid.xs), len(self.grid.ys))

    def best(self) -> CellStats:
        """The cell of the highest mean reward (the first if none has one)."""
        scored = [c for c in self.cells if not math.isnan(c.reward_mean)]
        return max(scored, key=lambda c: c.reward_mean) if scored else self.cells[0]

    def passing(self, reward: float) -> np.ndarray:
        """Per cell (as ``rewards``), whether its mean reward reaches ``reward``."""
        r = self.rewards()
        return np.nan_to_num(r, nan=-np.inf) >= reward

    def area_cm2(self, reward: float) -> float:
        """The kickable area at ``reward``: passing cells x the cell area, cm^2."""
        return float(self.passing(reward).sum()) * self.grid.cell_area_cm2

    def area_inside_cm2(self, reward: float, rect=None) -> float:
        """The part of the kickable area inside ``rect`` (default: the training rectangle)."""
        (x0, x1), (y0, y1) = rect or self.rectangle
        g, mask = self.grid, self.passing(reward)
        ox = [_overlap(x - g.step_x / 2, x + g.step_x / 2, x0, x1) for x in g.xs]
        oy = [_overlap(y - g.step_y / 2, y + g.step_y / 2, y0, y1) for y in g.ys]
        return float((np.outer(ox, oy) * mask).sum()) * 1e4

    def summary(self, reward: float) -> dict:
        """The map's figures at threshold ``reward`` (JSON values)."""
        (x0, x1), (y0, y1) = self.rectangle
        rect_cm2 = (x1 - x0) * (y1 - y0) * 1e4
        inside = self.area_inside_cm2(reward)
        played = [c for c in self.cells if c.valid]
        falls = (sum(c.falls_per_100 * c.valid for c in played) / sum(c.valid for c in played)
                 if played else math.nan)
        return _json({"kick": self.kick.ref, "robot": self.kick.robot, "task": self.kick.task,
                      "threshold_reward": reward, "cells_passing": int(self.passing(reward).sum()),
                      "area_cm2": self.area_cm2(reward), "area_in_training_cm2": inside,
                      "training_share": inside / rect_cm2, "best_cell": asdict(self.best()),
                      "no_trigger_cells": sum(1 for c in self.cells if c.kicks and not c.valid),
                      "falls_per_100": falls, "interrupted": self.interrupted})


def _overlap(a0: float, a1: float, b0: float, b1: float) -> float:
    return max(0.0, min(a1, b1) - max(a0, b0))


def _json(value):
    """nan as None and floats to 9 decimals, recursively (JSON has no nan)."""
    if isinstance(value, dict):
        return {k: _json(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_json(v) for v in value]
    if isinstance(value, float):
        return None if math.isnan(value) else round(value, 9)
    return value


# --- running and writing ---------------------------------------------------------------------
def run_area(info: KickInfo, grid: AreaGrid, settings: EngineSettings | None = None,
             on_result: Callable[[int, EpisodeResult], None] | None = None) -> AreaMap:
    """Play ``info``'s kick over ``grid``; ``on_result(done, result)`` after each kick."""
    evaluation: Evaluation = evaluate(info, grid.scenarios(), settings, on_result)
    cells = cell_stats(grid, evaluation.results, info.task == "multidir")
    return AreaMap(info, grid, cells, evaluation.interrupted)


CELL_FIELDS = ("kick", "x", "y", "kicks", "valid", "reward_mean", "falls_per_100",
               "distance_mean", "passes")


def write_cells(path, maps: Sequence[tuple[AreaMap, float]]) -> None:
    """One CSV row per cell of every (map, threshold reward), atomically."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=CELL_FIELDS)
    writer.writeheader()
    for amap, reward in maps:
        for cell, passes in zip(amap.cells, amap.passing(reward).reshape(-1)):
            writer.writerow({"kick": amap.kick.ref, **asdict(cell), "passes": int(passes)})
    write_text(path, buf.getvalue())


def summary(maps: Sequence[tuple[AreaMap, float]], threshold: Threshold) -> dict:
    """summary.json's content: the grid, threshold, training rectangle and each map's areas."""
    first = maps[0][0]
    (x0, x1), (y0, y1) = first.rectangle
    out = {"grid": first.grid.as_dict(),
           "threshold": {"given": threshold.describe(), "reward": maps[0][1],
                         "rule": "a cell passes when its mean reward >= reward"
                                 + (f" ({threshold.describe()} of {first.kick.ref}'s best cell)"
                                    if threshold.share else "")},
           "training_rectangle": {"x": [x0, x1], "y": [y0, y1],
                                  "area_cm2": (x1 - x0) * (y1 - y0) * 1e4},
           "kick": maps[0][0].summary(maps[0][1])}
    if len(maps) > 1:
        out["vs"] = maps[1][0].summary(maps[1][1])
    return _json(out)
