"""A kick as the game sees it: outcome draws from its records, line-up time, shot range.

A straight kick's outcome is a record drawn uniformly from its kickable records (valid,
started in a kickable cell): the player lines up somewhere in the kickable area.  A
multi-directional kick's is drawn from the kickable records of the aim cell nearest the
desired (direction, distance) it chose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kicklab.duel.params import GameParams
from kicklab.duel.records import KickRecords
from kicklab.errors import KicklabError


@dataclass(frozen=True)
class KickModel:
    """The draws and timings of one kick in a game."""

    name: str
    multidir: bool
    ends: np.ndarray  #: ball displacements of the kickable records, (n, 2) m, kick frame
    fell: np.ndarray  #: per kickable record, whether the robot fell
    aims: np.ndarray  #: the aim cells (direction deg, distance m), (m, 2); empty if straight
    aim_rows: tuple[np.ndarray, ...]  #: per aim cell, its rows of ``ends``
    align_s: float  #: fine line-up time, s
    shot_range: float  #: shoots when the goal is this close, m
    directions: tuple[float, float] = (0.0, 0.0)  #: trained desired directions, deg
    distances: tuple[float, float] = (0.0, 0.0)  #: trained desired distances, m
    offset: float = 0.0  #: a straight kick's mean ball direction in its frame, rad (the
    #: player aims that much to the other side, as teams calibrate their kicks)

    def draw(self, rng: np.random.Generator, desired: tuple[float, float] | None = None
             ) -> tuple[np.ndarray, bool]:
        """(ball displacement in the kick frame, fell) of one kick."""
        if self.multidir and desired is not None:
            rows = self.aim_rows[self.nearest_aim(*desired)]
        else:
            rows = np.arange(len(self.ends))
        k = rows[int(rng.integers(len(rows)))]
        return self.ends[k], bool(self.fell[k])

    def nearest_aim(self, direction_deg: float, distance: float) -> int:
        """The aim cell nearest (direction, distance), 15 deg counting as 1 m."""
        d = (self.aims[:, 0] - direction_deg) / 15.0, self.aims[:, 1] - distance
        return int(np.argmin(d[0] ** 2 + d[1] ** 2))


def _aim_cells(records: KickRecords, ok: np.ndarray) -> tuple[np.ndarray, tuple]:
    """The aim cells and, per cell, its kickable rows (its valid rows if none is kickable),
    as indices into the valid rows."""
    desired = records.table[:, 2:4]
    valid = records.valid
    aims = np.unique(desired[valid], axis=0)
    index = -np.ones(len(desired), dtype=int)
    index[valid] = np.arange(valid.sum())
    rows = []
    for a in aims:
        cell = np.all(desired == a, axis=1) & valid
        pick = cell & ok if (cell & ok).any() else cell
        rows.append(index[pick])
    return aims, tuple(rows)


def kick_model(records: KickRecords, params: GameParams | None = None,
               directions: tuple[float, float] = (-30.0, 30.0),
               distances: tuple[float, float] = (3.0, 10.0)) -> KickModel:
    """The game's view of a kick's records (``directions``/``distances``: a
    multi-directional kick's trained band)."""
    params = params or GameParams()
    valid = records.valid
    if not valid.any():
        raise KicklabError(f"kick {records.kick!r} has no valid records to play with")
    ok = records.kickable()
    ends, fell = records.ends, records.column("fell") > 0
    reach = np.hypot(*ends[ok].T)
    if records.task == "multidir":
        aims, rows = _aim_cells(records, ok)
        long = np.isclose(records.column("desired_distance"), distances[1]) & ok
        reach = np.hypot(*ends[long].T) if long.any() else reach
        return KickModel(records.kick, True, ends[valid], fell[valid], aims, rows,
                         params.align_s(records.area_cm2),
                         float(np.median(reach)) + params.shot_margin, directions, distances)
    return KickModel(records.kick, False, ends[ok], fell[ok], np.zeros((0, 2)), (),
                     params.align_s(records.area_cm2),
                     float(np.median(reach)) + params.shot_margin, offset=mean_direction(ends[ok]))


def mean_direction(ends: np.ndarray) -> float:
    """The mean direction of ball displacements (n, 2), rad (0 if none)."""
    if len(ends) == 0:
        return 0.0
    a = np.arctan2(ends[:, 1], ends[:, 0])
    return float(np.arctan2(np.sin(a).mean(), np.cos(a).mean()))


def trained_band(ref: str) -> tuple[tuple[float, float], tuple[float, float]]:
    """A multi-directional kick's trained (directions, distances), from its profile (the
    evaluation band if the file does not say)."""
    from kicklab.evaluation import EVAL_DIRECTIONS, EVAL_DISTANCES
    from kicklab.kicks import load_kick

    profile = getattr(load_kick(ref), "meta", {}).get("profile") or {}
    return (tuple(profile.get("directions") or EVAL_DIRECTIONS),
            tuple(profile.get("distances") or EVAL_DISTANCES))
