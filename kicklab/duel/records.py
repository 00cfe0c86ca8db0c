"""Kick records: what a kick does from each start (and aim), measured in the physics world.

A record is one episode of the evaluation engine: the torso's start relative to the ball
(x, y, m), the desired direction and distance (multi-directional kicks; nan otherwise), the
ball's displacement (dx, dy, m, kick frame: x forward, y left), whether the robot fell, the
reward, and whether the physics guard rejected the episode.  A straight kick is measured
over a grid of starts covering its kickable area (``kicklab area``'s default grid); a
multi-directional kick over a grid of desired directions x distances, the starts spread
over the same start grid.

Records are cached per kick file: the key is the sha256 of the file's bytes, the world
version and the record spec, so a changed file, world or spec measures again.  The cache
files are JSON, written atomically; one that does not read back is measured again.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from kicklab.atomic import write_text
from kicklab.errors import KicklabError
from kicklab.evaluation import HELD_OUT_SEED, EngineSettings, KickInfo, Scenario, evaluate

#: first seed of the records' band (inside the held-out band, clear of its first 10 million)
RECORDS_SEED = HELD_OUT_SEED + 10_000_000
#: the start grid (cell centres, m): ``kicklab area``'s default, around the training rectangle
START_XS = tuple(round(-0.34 + 0.025 * i, 4) for i in range(11))
START_YS = tuple(round(-0.045 + 0.025 * i, 4) for i in range(9))
#: the aim grid of multi-directional kicks: desired directions (deg) and distances (m)
AIM_DIRECTIONS = tuple(float(d) for d in range(-45, 46, 15))
AIM_DISTANCES = tuple(float(d) for d in range(3, 11))
#: a start cell is kickable when its mean reward reaches this share of the best cell's
AREA_SHARE = 0.5
#: salt of a record's start draw within its cell
JITTER_KEY = 0x72656364
COLUMNS = ("start_x", "start_y", "desired_direction_deg", "desired_distance", "dx", "dy",
           "fell", "invalid", "reward")
CACHE_FORMAT = 1


@dataclass(frozen=True)
class RecordSpec:
    """What is measured: the start grid, kicks per cell, the aim grid and the first seed."""

    xs: tuple[float, ...] = START_XS  #: start cell centres, x (m, - = behind the ball)
    ys: tuple[float, ...] = START_YS  #: start cell centres, y (m, + = left; negated for left)
    per_cell: int = 4  #: straight kicks per start cell
    directions: tuple[float, ...] = AIM_DIRECTIONS  #: aim grid directions, deg (multidir)
    distances: tuple[float, ...] = AIM_DISTANCES  #: aim grid distances, m (multidir)
    per_aim: int = 6  #: multi-directional kicks per aim cell
    step: float = 0.025  #: start cell size, m
    first_seed: int = RECORDS_SEED

    def for_leg(self, leg: str) -> RecordSpec:
        """The spec of a kick of ``leg``: the start grid mirrored (y negated) for a left leg."""
        if leg != "left":
            return self
        return replace(self, ys=tuple(sorted(-y for y in self.ys)))

    def starts(self, n: int) -> list[tuple[float, float]]:
        """``n`` starts spread over the start grid: cells in turn, each draw uniform within
        its cell (from the seed of its episode)."""
        cells = [(x, y) for x in self.xs for y in self.ys]
        out = []
        for i in range(n):
            x, y = cells[i % len(cells)]
            jx, jy = np.random.default_rng([self.first_seed + i, JITTER_KEY]).uniform(-.5, .5, 2)
            out.append((x + float(jx) * self.step, y + float(jy) * self.step))
        return out

    def scenarios(self, task: str) -> list[Scenario]:
        """The episodes measured for a kick of ``task``."""
        if task != "multidir":
            n = len(self.xs) * len(self.ys) * self.per_cell
            return [Scenario(self.first_seed + i, start=s) for i, s in enumerate(self.starts(n))]
        aims = [(a, d) for a in self.directions for d in self.distances
                for _ in range(self.per_aim)]
        starts = self.starts(len(aims))
        return [Scenario(self.first_seed + i, start=s, direction_deg=a, distance=d)
                for i, (s, (a, d)) in enumerate(zip(starts, aims))]

    def episodes(self, task: str) -> int:
        """How many episodes a kick of ``task`` is measured with."""
        if task == "multidir":
            return len(self.directions) * len(self.distances) * self.per_aim
        return len(self.xs) * len(self.ys) * self.per_cell

    def as_dict(self) -> dict:
        """The spec as JSON values (part of the cache key)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


@dataclass
class KickRecords:
    """A kick's records as columns (``COLUMNS``), with the kick and the spec they came from."""

    kick: str
    task: str
    leg: str
    spec: RecordSpec
    table: np.ndarray  #: one row per episode, columns ``COLUMNS``
    cached: bool = False  #: read from the cache (not measured now)
    notes: list[str] = field(default_factory=list)

    def column(self, name: str) -> np.ndarray:
        """One column of the table."""
        return self.table[:, COLUMNS.index(name)]

    @property
    def starts(self) -> np.ndarray:
        """Torso starts relative to the ball, (n, 2) m."""
        return self.table[:, 0:2]

    @property
    def ends(self) -> np.ndarray:
        """Ball displacements in the kick frame, (n, 2) m."""
        return self.table[:, 4:6]

    @property
    def valid(self) -> np.ndarray:
        """Per record, whether the physics guard accepted it (the outcome draws use these)."""
        return self.column("invalid") == 0

    @property
    def invalid_count(self) -> int:
        """Records the physics guard rejected (kept out of every outcome draw)."""
        return int((~self.valid).sum())

    def cell_rewards(self) -> np.ndarray:
        """Mean reward of the valid records per start cell, (len xs, len ys); nan if none."""
        ix, iy = self._cells()
        out = np.full((len(self.spec.xs), len(self.spec.ys)), np.nan)
        reward, valid = self.column("reward"), self.valid
        for i in range(out.shape[0]):
            for j in range(out.shape[1]):
                sel = valid & (ix == i) & (iy == j)
                if sel.any():
                    out[i, j] = float(reward[sel].mean())
        return out

    def _cells(self) -> tuple[np.ndarray, np.ndarray]:
        xs, ys = np.asarray(self.spec.xs), np.asarray(self.spec.ys)
        ix = np.abs(self.starts[:, :1] - xs[None]).argmin(axis=1)
        iy = np.abs(self.starts[:, 1:2] - ys[None]).argmin(axis=1)
        return ix, iy

    def passing_cells(self) -> np.ndarray:
        """Per start cell, whether it is kickable (mean reward >= ``AREA_SHARE`` x the best
        cell's, as ``kicklab area``'s default threshold)."""
        r = self.cell_rewards()
        if np.isnan(r).all():
            return np.zeros_like(r, dtype=bool)
        return np.nan_to_num(r, nan=-np.inf) >= AREA_SHARE * np.nanmax(r)

    @property
    def area_cm2(self) -> float:
        """The kickable area: kickable cells x the cell area, cm^2."""
        return float(self.passing_cells().sum()) * self.spec.step ** 2 * 1e4

    def kickable(self) -> np.ndarray:
        """Per record: valid and started in a kickable cell (all valid ones if none is)."""
        ix, iy = self._cells()
        inside = self.passing_cells()[ix, iy] & self.valid
        return inside if inside.any() else self.valid

    def summary(self) -> dict:
        """The records' figures (JSON values)."""
        ok = self.kickable()
        dist = np.hypot(*self.ends[ok].T) if ok.any() else np.array([math.nan])
        return {"kick": self.kick, "task": self.task, "records": len(self.table),
                "invalid": self.invalid_count, "kickable_records": int(ok.sum()),
                "area_cm2": round(self.area_cm2, 3),
                "distance_median_m": round(float(np.median(dist)), 3),
                "falls_per_100": round(100 * float(self.column("fell")[ok].mean()), 2)
                if ok.any() else None, "cached": self.cached}


def cripple(records: KickRecords, factor: float) -> KickRecords:
    """A copy of ``records`` whose every ball displacement is scaled by ``factor`` (a
    deliberately weakened kick for sanity checks: 0.5 = half distance, 0 = no kick; a
    factor > 1 stretches it)."""
    table = records.table.copy()
    table[:, 4:6] *= factor
    return replace(records, kick=f"{records.kick}*{factor:g}", table=table, cached=False,
                   notes=[*records.notes, f"displacements x {factor:g}"])


def median_distance(records: KickRecords) -> float:
    """The median ball distance of the kickable records, m."""
    return float(np.median(np.hypot(*records.ends[records.kickable()].T)))


def stretch_to(records: KickRecords, median_m: float) -> KickRecords:
    """``cripple`` by the factor that moves the kickable records' median distance to
    ``median_m`` (a factor > 1 stretches: a stand-in for a longer kick of the same shape)."""
    return cripple(records, median_m / median_distance(records))


# --- measuring ---------------------------------------------------------------------------
def rows_of(results) -> np.ndarray:
    """The records table of a list of ``EpisodeResult``."""
    rows = [(*r.start_offset[:2], r.desired_direction_deg, r.desired_distance, *r.ball_end[:2],
             float(r.fell), float(r.invalid is not None), r.reward) for r in results]
    return np.array(rows, dtype=float).reshape(-1, len(COLUMNS))


def measure(info: KickInfo, spec: RecordSpec, workers: int = 2,
            on_result: Callable[[int, object], None] | None = None) -> KickRecords:
    """Play ``info``'s kick over the spec's episodes (a KicklabError if interrupted)."""
    spec = spec.for_leg(info.leg)
    ev = evaluate(info, spec.scenarios(info.task), EngineSettings(workers=workers), on_result)
    if ev.interrupted:
        raise KicklabError(f"interrupted while measuring {info.ref!r}: nothing cached")
    return KickRecords(info.ref, info.task, info.leg, spec, rows_of(ev.played()))


# --- the cache ---------------------------------------------------------------------------
def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/kicklab/records`` (``~/.cache/kicklab/records`` without it)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "kicklab" / "records"


def kick_file(ref: str) -> Path:
    """The file of a kick reference (a bundled name or a path)."""
    from kicklab.kicks import bundled_kicks

    path = bundled_kicks().get(ref) or Path(ref)
    if not path.is_file():
        raise KicklabError(f"unknown kick {ref!r}: not a file or bundled kick")
    return path


def cache_key(ref: str, spec: RecordSpec) -> str:
    """sha256 of the kick file's bytes, the world version and the record spec."""
    from kicklab.robot import WORLD_VERSION

    h = hashlib.sha256(kick_file(ref).read_bytes())
    h.update(json.dumps({"world": WORLD_VERSION, "spec": spec.as_dict(),
                         "format": CACHE_FORMAT}, sort_keys=True).encode())
    return h.hexdigest()


def cache_path(cache_dir: Path, ref: str, key: str) -> Path:
    """Where the records of ``ref`` with ``key`` are cached."""
    return Path(cache_dir) / f"{kick_file(ref).stem}-{key[:20]}.json"


def to_json(records: KickRecords, key: str) -> str:
    """The cache file's text (nan written as null; floats exact)."""
    rows = [[None if math.isnan(v) else float(v) for v in row] for row in records.table]
    return json.dumps({"format": CACHE_FORMAT, "key": key, "kick": records.kick,
                       "task": records.task, "leg": records.leg, "spec": records.spec.as_dict(),
                       "columns": list(COLUMNS), "rows": rows}) + "\n"


def from_json(text: str, key: str) -> KickRecords:
    """Records of a cache file's text; ValueError unless it is whole and has ``key``."""
    data = json.loads(text)
    if data.get("key") != key or data.get("columns") != list(COLUMNS):
        raise ValueError("key or columns differ")
    spec = data["spec"]
    spec = RecordSpec(**{k: tuple(v) if isinstance(v, list) else v for k, v in spec.items()})
    table = np.array([[math.nan if v is None else v for v in row] for row in data["rows"]],
                     dtype=float).reshape(-1, len(COLUMNS))
    return KickRecords(data["kick"], data["task"], data["leg"], spec, table, cached=True)


def load_records(info: KickInfo, spec: RecordSpec | None = None, cache_dir: Path | None = None,
                 workers: int = 2, on_result: Callable[[int, object], None] | None = None,
                 on_warning: Callable[[str], None] | None = None) -> KickRecords:
    """The records of ``info``'s kick: from the cache, else measured and cached.

    A cache file that does not read back is measured again (``on_warning`` hears why)."""
    spec = (spec or RecordSpec()).for_leg(info.leg)
    key = cache_key(info.ref, spec)
    path = cache_path(cache_dir or default_cache_dir(), info.ref, key)
    if path.exists():
        try:
            return replace(from_json(path.read_text(), key), kick=info.ref)
        except (ValueError, KeyError, TypeError) as e:
            if on_warning is not None:
                on_warning(f"cached records {path} are unreadable ({type(e).__name__}); "
                           "measuring again")
    records = measure(info, spec, workers, on_result)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text(path, to_json(records, key))
    return records
