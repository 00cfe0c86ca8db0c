"""Kick statistics over episode results: the figures ``kicklab eval`` prints and saves."""

from __future__ import annotations

import csv
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from kicklab.atomic import write_text
from kicklab.episodes import EpisodeResult

#: a kick whose ball ends closer than this to its start missed the ball (m)
MISS_DISTANCE = 0.5
#: a straight kick shorter than this counts as a short kick (the paper's 5 m)
SHORT_DISTANCE = 5.0


@dataclass(frozen=True)
class Summary:
    """Kick statistics of valid episodes; falls, misses and short kicks per 100 kicks."""

    kicks: int  #: episodes played
    valid: int  #: episodes the physics guard accepted (the figures below are theirs)
    invalid_per_100: float
    distance_mean: float
    distance_median: float
    distance_p10: float
    distance_max: float
    direction_error_deg: float  #: mean |kicked - desired direction| of kicks without a fall
    distance_error: float  #: mean |kicked - desired distance| (multi-directional; else nan)
    falls_per_100: float
    under5_per_100: float
    misses_per_100: float
    reward_mean: float

    def as_dict(self) -> dict[str, float]:
        """The summary as plain numbers (JSON)."""
        return {k: (None if isinstance(v, float) and math.isnan(v) else v)
                for k, v in asdict(self).items()}


def _per_100(flags) -> float:
    flags = np.asarray(flags, dtype=float)
    return 100.0 * float(flags.mean()) if flags.size else math.nan


def summarise(results: list[EpisodeResult], multidir: bool = False) -> Summary:
    """The ``Summary`` of ``results`` (invalid episodes counted, then left out)."""
    valid = [r for r in results if r.invalid is None]
    d = np.array([r.distance for r in valid])
    up = [r for r in valid if not r.fell]
    direction_error = (float(np.mean([abs(r.direction_deg - r.desired_direction_deg)
                                      for r in up])) if up else math.nan)
    distance_error = (float(np.mean([abs(r.distance - r.desired_distance) for r in up]))
                      if up and multidir else math.nan)
    stat = (lambda f: float(f(d))) if d.size else (lambda f: math.nan)
    return Summary(
        kicks=len(results), valid=len(valid),
        invalid_per_100=_per_100([r.invalid is not None for r in results]),
        distance_mean=stat(np.mean), distance_median=stat(np.median),
        distance_p10=stat(lambda x: np.percentile(x, 10)), distance_max=stat(np.max),
        direction_error_deg=direction_error, distance_error=distance_error,
        falls_per_100=_per_100([r.fell for r in valid]),
        under5_per_100=_per_100(d < SHORT_DISTANCE),
        misses_per_100=_per_100(d < MISS_DISTANCE),
        reward_mean=float(np.mean([r.reward for r in valid])) if valid else math.nan)


RECORD_FIELDS = ("seed", "start_x", "start_y", "desired_direction_deg", "desired_distance",
                 "distance", "direction_deg", "ball_x", "ball_y", "fell", "stable_cycles",
                 "reward", "invalid")


def record_row(r: EpisodeResult) -> dict:
    """One episode as a flat CSV row."""
    return {"seed": r.seed, "start_x": float(r.start_offset[0]),
            "start_y": float(r.start_offset[1]),
            "desired_direction_deg": r.desired_direction_deg,
            "desired_distance": r.desired_distance, "distance": r.distance,
            "direction_deg": r.direction_deg, "ball_x": float(r.ball_end[0]),
            "ball_y": float(r.ball_end[1]), "fell": int(r.fell),
            "stable_cycles": r.stable_cycles, "reward": r.reward, "invalid": r.invalid or ""}


def write_records(path: str | Path, results: list[EpisodeResult]) -> None:
    """Write one CSV row per episode (atomically)."""
    import io

    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=RECORD_FIELDS)
    writer.writeheader()
    for r in results:
        writer.writerow(record_row(r))
    write_text(path, buf.getvalue())
