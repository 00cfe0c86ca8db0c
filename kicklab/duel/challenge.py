"""The magmaChallenge kick challenge, played in the physics world for two kicks.

Attempt i puts the ball 3 + (i mod 10) m from a target point (3, 4, ..., 12 m for ten
attempts), the target at an angle drawn uniformly in +-30 deg, the robot behind the ball at
a start drawn from the kick's kickable records.  kicklab kicks do not walk: the robot is
placed, it does not walk up.  The score of an attempt is the resting ball's distance from
the target (lower is better); a kick's score is the mean over its valid attempts.

The world is rotation-invariant, so an attempt is played as a ``Scenario``: a straight kick
faces the target (the target at (d, 0) in the kick frame); a multi-directional kick faces
the field's +x and is given the desired (angle, d), d clipped to its trained distances.
Both kicks play the same attempts (distances, angles and episode seeds).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from kicklab.duel.records import KickRecords
from kicklab.evaluation import HELD_OUT_SEED, KickInfo, Scenario, Trial, play_trials

#: first episode seed of the challenge band
CHALLENGE_SEED = HELD_OUT_SEED + 20_000_000
CHALLENGE_KEY, START_KEY = 0x6368616C, 0x73746172
ANGLE_DEG = 30.0


@dataclass(frozen=True)
class Attempt:
    """One attempt: the target's distance (m) and angle (deg) from the ball, its seed."""

    index: int
    distance: float
    angle_deg: float
    seed: int

    @property
    def target(self) -> np.ndarray:
        """The target in the field frame (x: the robot's facing for a multidir kick), m."""
        a = math.radians(self.angle_deg)
        return self.distance * np.array([math.cos(a), math.sin(a)])


def attempts(n: int, seed: int = 0) -> list[Attempt]:
    """The challenge's ``n`` attempts for ``seed`` (the same for every kick)."""
    out = []
    for i in range(n):
        angle = np.random.default_rng([seed, CHALLENGE_KEY, i]).uniform(-ANGLE_DEG, ANGLE_DEG)
        out.append(Attempt(i, 3.0 + i % 10, float(angle), CHALLENGE_SEED + seed * 10_000 + i))
    return out


def start_for(records: KickRecords, attempt: Attempt) -> tuple[float, float]:
    """The robot's start for an attempt: a kickable record's start, drawn from its seed."""
    rows = np.flatnonzero(records.kickable())
    k = rows[int(np.random.default_rng([attempt.seed, START_KEY]).integers(len(rows)))]
    return float(records.starts[k, 0]), float(records.starts[k, 1])


def setup(attempt: Attempt, records: KickRecords,
          distances: tuple[float, float] | None = None) -> tuple[Scenario, np.ndarray]:
    """(scenario, target in the kick frame) of an attempt for a kick (``distances``: a
    multi-directional kick's trained band; None for a straight kick)."""
    start = start_for(records, attempt)
    if distances is None:
        return Scenario(attempt.seed, start=start), np.array([attempt.distance, 0.0])
    d = float(np.clip(attempt.distance, *distances))
    return (Scenario(attempt.seed, start=start, direction_deg=attempt.angle_deg, distance=d),
            attempt.target)


def score(ball_end: np.ndarray, target: np.ndarray) -> float:
    """An attempt's score: the resting ball's distance from the target, m."""
    return float(np.hypot(*(np.asarray(ball_end[:2], dtype=float) - target)))


@dataclass(frozen=True)
class AttemptResult:
    """One kick's attempt: where the target and ball were (kick frame), score, fall."""

    kick: str
    attempt: int
    distance: float
    angle_deg: float
    target_x: float
    target_y: float
    ball_x: float
    ball_y: float
    score: float
    fell: bool
    invalid: bool

    def row(self) -> dict:
        """The attempt as an ``attempts.csv`` row."""
        return asdict(self)


def run_challenge(infos: Sequence[KickInfo], records: Sequence[KickRecords],
                  distances: Sequence[tuple[float, float] | None], n: int, seed: int = 0,
                  workers: int = 2, on_result: Callable[[int, object], None] | None = None
                  ) -> tuple[list[list[AttemptResult]], bool]:
    """(per kick, its attempts' results; interrupted) of ``n`` attempts for every kick."""
    plan = attempts(n, seed)
    setups = [[setup(a, r, d) for a in plan] for r, d in zip(records, distances)]
    trials = [Trial(info, sc) for info, s in zip(infos, setups) for sc, _ in s]
    out = play_trials(trials, workers, 0.0, on_result)
    results = []
    for k, (info, s) in enumerate(zip(infos, setups)):
        rows = []
        for a, (_, target), res in zip(plan, s, out.results[k * n:(k + 1) * n]):
            if res is not None:
                rows.append(AttemptResult(info.ref, a.index, a.distance, a.angle_deg,
                                          *map(float, target), *map(float, res.ball_end[:2]),
                                          score(res.ball_end, target), bool(res.fell),
                                          res.invalid is not None))
        results.append(rows)
    return results, out.interrupted


def challenge_summary(results: Sequence[Sequence[AttemptResult]]) -> dict:
    """Per kick: mean score over valid attempts, falls, invalid; a paired test of scores."""
    from scipy import stats as sps

    kicks = []
    for rows in results:
        ok = [r for r in rows if not r.invalid]
        kicks.append({"kick": rows[0].kick if rows else None, "attempts": len(rows),
                      "valid": len(ok), "falls": sum(r.fell for r in rows),
                      "invalid": len(rows) - len(ok),
                      "mean_score_m": float(np.mean([r.score for r in ok])) if ok else math.nan})
    out = {"kicks": kicks, "lower_is_better": True}
    if len(results) == 2:
        both = [(a.score, b.score) for a, b in zip(*results)
                if a.attempt == b.attempt and not (a.invalid or b.invalid)]
        d = [a - b for a, b in both if a != b]
        p = float(sps.wilcoxon(d).pvalue) if d else 1.0
        out["test"] = {"name": "Wilcoxon signed-rank, two-sided, on per-attempt score "
                               "differences", "pairs": len(both), "p_value": p}
    return out
