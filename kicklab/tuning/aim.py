"""Find aim offsets for a straight kick by CMA-ES on the multi-directional task.

The straight kick plays as a ``kicklab.kicks.reach.ReachKick`` with aim tables: every leg
joint's angle action moves by an offset that grows with the desired direction (``aim_left``
for a target to the left, ``aim_right`` to the right, full at 45 deg) and with how short the
desired distance is (``shorten``, full at 3 m, none at 10 m).  CMA-ES searches the gains for
the mean multi-directional reward (-45..45 deg, 3..10 m, no distance credit on a fall) on
seeds from ``TUNE_SEED``, the same seeds for every candidate; the best candidate and the
final CMA-ES mean are then measured on seeds from ``TEST_SEED``, never tuned on, on the
evaluation band (-30..30 deg), and the highest of them and the start is kept (``keep_best``).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kicklab.aiming import AimFit, aim_fit
from kicklab.episodes import EpisodeResult
from kicklab.errors import KicklabError
from kicklab.evaluation import KickInfo, Scenario, kick_info
from kicklab.kicks.reach import (
    AIM_TABLES,
    MAX_GAIN,
    SPEED_SUFFIX,
    WINDOW_MARK,
    Aim,
    is_curve,
    split_entry,
)
from kicklab.tuning.search import (
    Report,
    base_ref,
    candidate_folder,
    check_counts,
    cma_search,
    play_groups,
    quiet,
    write_candidate,
)

TUNE_SEED, TEST_SEED = 950_000_000, 960_000_000
DEFAULT_KICK = "trained/ppo-straight-2/kicks/update-00742.kick"
TUNE_BAND, TEST_BAND = (-45.0, 45.0), (-30.0, 30.0)
DISTANCES = (3.0, 10.0)
LEGS, ENTRIES = ("right", "left", "both"), ("angle", "speed", "both")


def band_env(directions: tuple[float, float], distances: tuple[float, float] = DISTANCES
             ) -> dict:
    """The multidir env settings of a search band: no distance credit on a fall."""
    return {"directions": tuple(directions), "distances": tuple(distances), "fall_credit": 0.0}


@dataclass(frozen=True)
class AimSearch:
    """What the aim search does (the ``kicklab tune aim`` options)."""

    kick: str = DEFAULT_KICK
    start: str | None = None  #: an aim kick file to start from (its base is the kick)
    tables: tuple[str, ...] = AIM_TABLES
    legs: str = "both"
    entries: str = "angle"
    keys: tuple[str, ...] = ()  #: only these gain keys per table (instead of legs/entries)
    #: shorten in full at the first (m), none from the second
    distances: tuple[float, float] = DISTANCES
    evals: int = 600
    episodes: int = 40
    test_episodes: int = 300
    sigma: float = 0.05
    seed: int = 1
    name: str = "ppo-aim"
    workers: int = 2


@dataclass(frozen=True)
class AimResult:
    """The start's and the found kick's figures, which one was kept, and its aim."""

    kick: str  #: the straight kick aimed (the written file's base)
    gains: int  #: how many gains were searched
    start_tune: AimFit
    start_test: AimFit
    best_test: AimFit
    mean_test: AimFit
    kept: str  #: "best candidate", "CMA-ES mean" or "start (no candidate beat it)"
    aim: Aim


def entries(robot: str, legs: str, kinds: str) -> list[str]:
    """Gain keys of one table: leg joints of ``legs`` (right/left/both), their angle and/or
    max-speed entries (``kinds``: angle/speed/both)."""
    from kicklab.robot import get_robot

    joints = [j.effector for j in get_robot(robot).joints if j.group == "leg"
              and (legs == "both" or j.effector[0] == legs[0])]
    keys = []
    for eff in joints:
        keys += ([eff] if kinds in ("angle", "both") else []) \
            + ([eff + SPEED_SUFFIX] if kinds in ("speed", "both") else [])
    return keys


def aim_of(layout: Sequence[tuple[str, str]], x, start: Aim) -> Aim:
    """``start``'s tables with the (table, key) entries of ``layout`` set from ``x``, each
    clipped to the +-MAX_GAIN a kick file allows (so the kick tuned is the kick written)."""
    tables = {t: dict(getattr(start, t)) for t in AIM_TABLES}
    for (table, key), g in zip(layout, np.clip(np.asarray(x, dtype=float), -MAX_GAIN, MAX_GAIN)):
        tables[table][key] = float(g)
    return dataclasses.replace(start, **tables)


def keep_best(options: Sequence[tuple[str, np.ndarray, float]]) -> tuple[str, np.ndarray]:
    """(label, gains) of the option with the highest mean test reward; the first wins ties.
    Each option is (label, gains, its mean test reward)."""
    label, gains, _ = max(options, key=lambda o: o[2])  # max keeps the first
    return label, gains


def spec_toml(spec) -> str:
    """A distance field as TOML: ``[lo, hi]`` or a curve ``[[m, value], ...]``."""
    if is_curve(spec):
        return "[" + ", ".join(f"[{d!r}, {v!r}]" for d, v in spec) + "]"
    return f"[{spec[0]!r}, {spec[1]!r}]"


def _toml_key(key: str) -> str:
    """A gain key as a TOML key: bare, or quoted when it has a cycle window (``rle2@4-8``)."""
    return key if WINDOW_MARK not in key else json.dumps(key)


def base_world(base: str) -> int | None:
    """The world a base kick (bundled name or path) was made in, which its aim file shares so
    that the base plays uncarried under the offsets (None: the base cannot be read here)."""
    from kicklab.kickfile import read_kick_file
    from kicklab.kicks import bundled_kicks, toml_world
    from kicklab.kicks.carried import world_of

    path = bundled_kicks().get(base) or Path(base)
    try:
        return toml_world(path) if path.suffix == ".toml" else world_of(read_kick_file(path)[1])
    except (KicklabError, OSError):
        return None


def aim_toml(name: str, base: str, aim: Aim, made_by: str,
             by: str = "kicklab tune aim", zeros: bool = False) -> str:
    """The kick file for these gains (found by ``by``); gains that round to 0 are left out
    unless ``zeros`` (a candidate file then holds every table it is searched in)."""
    world = base_world(base)
    lines = [f"# Aim offsets for {base}, found by {by}.",
             f"name = {json.dumps(name)}", f"base = {json.dumps(base)}",
             *([f"world = {world}"] if world is not None else []),
             f"aim_full = {aim.full_deg!r}",
             f"aim_distances = {spec_toml(aim.distances)}"]
    if aim.residual is not None:
        lines.append(f"residual_distances = {spec_toml(aim.residual)}")
    lines.append(f"made_by = {json.dumps(made_by)}")
    for table in AIM_TABLES:
        gains = {k: g for k, g in getattr(aim, table).items() if zeros or round(g, 4)}
        if gains:
            lines += ["", f"[{table}]"] + [f"{_toml_key(k)} = {round(g, 4)!r}"
                                           for k, g in gains.items()]
    return "\n".join(lines) + "\n"


def start_of(s: AimSearch) -> tuple[str, Aim]:
    """(the straight kick to aim, the aim to start from)."""
    if not s.start:
        return s.kick, Aim(distances=tuple(s.distances))
    from kicklab.kicks import load_kick
    from kicklab.kicks.carried import unwrap
    from kicklab.kicks.reach import ReachKick

    first = load_kick(s.start)
    if not isinstance(unwrap(first), ReachKick):
        raise KicklabError(f"--start {s.start}: not an aim (reach) kick file")
    return str(first.base_path), first.aim


def _window_ok(key: str) -> bool:
    try:
        split_entry(key)
    except ValueError:
        return False
    return True


def check_search(s: AimSearch) -> None:
    """Counts at least 1, a positive step size, known tables and 0 < LO < HI distances."""
    check_counts(evals=s.evals, episodes=s.episodes, test_episodes=s.test_episodes,
                 workers=s.workers)
    if s.sigma <= 0 or not 0 < s.distances[0] < s.distances[1]:
        raise KicklabError("--sigma must be > 0, --distances LO HI with 0 < LO < HI")
    bad = [t for t in s.tables if t not in AIM_TABLES] + [v for v, ok in (
        (s.legs, LEGS), (s.entries, ENTRIES)) if v not in ok]
    if bad:
        raise KicklabError(f"unknown choice {bad[0]!r} (tables: {', '.join(AIM_TABLES)}; legs: "
                           f"{', '.join(LEGS)}; entries: {', '.join(ENTRIES)})")
    kick_ref, _ = start_of(s)
    layout_of(s, kick_info(kick_ref).robot)


def layout_of(s: AimSearch, robot: str) -> list[tuple[str, str]]:
    """The (table, key) of every searched gain."""
    keys = list(s.keys) or entries(robot, s.legs, s.entries)
    legal = set(entries(robot, "both", "both"))
    bad = [k for k in keys if k.partition(WINDOW_MARK)[0] not in legal or not _window_ok(k)]
    if bad:
        raise KicklabError(f"--keys: {bad[0]} is not a leg joint's angle or _speed entry (with "
                           "an optional cycle window @A-B)")
    return [(t, k) for t in dict.fromkeys(s.tables) for k in dict.fromkeys(keys)]


def tune_aim(s: AimSearch, report: Report = quiet) -> AimResult:
    """Tune the aim tables; the start's and the result's figures and the kept aim."""
    check_search(s)
    kick_ref, start = start_of(s)
    robot = kick_info(kick_ref).robot
    layout = layout_of(s, robot)
    x0 = np.array([getattr(start, t).get(k, 0.0) for t, k in layout])
    tune = [Scenario(TUNE_SEED + i) for i in range(s.episodes)]
    test = [Scenario(TEST_SEED + i) for i in range(s.test_episodes)]
    base = base_ref(kick_ref)

    def play(xs, bands, stage) -> list[list[EpisodeResult]]:
        with candidate_folder() as folder:
            infos = [KickInfo(write_candidate(folder, i, aim_toml(
                s.name, base, aim_of(layout, x, start), "", zeros=True)), robot,
                "multidir")
                for i, x in enumerate(xs)]
            return play_groups([(i, sc, env) for i in infos for sc, env in bands],
                               s.workers, report, stage)

    tune_band, test_band = (tune, band_env(TUNE_BAND)), (test, band_env(TEST_BAND))
    start_tune, start_test = play([x0], [tune_band, test_band], "the start")
    best, _, mean = cma_search(
        x0, s.sigma, s.seed, s.evals,
        lambda xs: [aim_fit(r).reward_mean for r in play(xs, [tune_band], "candidates")],
        report)
    best_test, mean_test = play([best, mean], [test_band], "the best and the mean")
    fits = [aim_fit(r) for r in (start_tune, start_test, best_test, mean_test)]
    label, pick = keep_best([("best candidate", best, fits[2].reward_mean),
                             ("CMA-ES mean", mean, fits[3].reward_mean),
                             ("start (no candidate beat it)", x0, fits[1].reward_mean)])
    return AimResult(kick_ref, len(layout), *fits, label, aim_of(layout, pick, start))
