"""The evaluation engine: play one kick over a list of scenarios, on worker processes.

A ``Scenario`` names one episode: its seed, and optionally the torso's start relative to
the ball, the desired direction and distance (multi-directional kicks) -- whatever is left
open is drawn from the seed as in training.  ``evaluate`` plays a kick over scenarios and
returns one ``EpisodeResult`` per scenario, in the scenarios' order.  An episode depends on
its scenario only (its seed seeds the env and any action noise), so the results are the same
whatever the number of workers.  Ctrl-C returns what was played so far (``interrupted``).

The seed bands are named here once: training draws its env seeds from
``profile.seed * 1,000,003 + update`` upward (below ``MONITOR_SEED`` for any profile seed
under 800); picking a checkpoint uses the monitoring band; figures quoted for a kick use the
held-out band, which no choice ever looked at.
"""

from __future__ import annotations

import multiprocessing as mp
import signal
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

from kicklab.episodes import EpisodeResult

#: first seed of the monitoring band (picking a checkpoint, calibrating, tuning)
MONITOR_SEED = 800_000_000
#: first seed of the held-out band (the figures quoted for a kick)
HELD_OUT_SEED = 900_000_000
#: the evaluation band of multi-directional kicks: desired direction (deg) and distance (m)
EVAL_DIRECTIONS = (-30.0, 30.0)
EVAL_DISTANCES = (3.0, 10.0)
#: salt of an episode's action-noise generator (with the episode's seed)
NOISE_KEY = 0x6E6F6973


@dataclass(frozen=True)
class Scenario:
    """One episode: its seed and what is fixed about it (None: drawn from the seed)."""

    seed: int
    start: tuple[float, float] | None = None  #: torso start relative to the ball (x, y), m
    direction_deg: float | None = None  #: desired direction (multi-directional kicks)
    distance: float | None = None  #: desired distance, m (multi-directional kicks)

    def options(self) -> dict:
        """The env reset options of this scenario."""
        out: dict = {}
        if self.start is not None:
            out["start"] = tuple(float(v) for v in self.start)
        if self.direction_deg is not None or self.distance is not None:
            if self.direction_deg is None or self.distance is None:
                raise ValueError("a scenario fixes both the desired direction and distance")
            out["desired"] = (float(self.direction_deg), float(self.distance))
        return out


@dataclass(frozen=True)
class KickInfo:
    """What the engine needs to know about a kick: its reference, robot and task."""

    ref: str
    robot: str
    task: str
    trust: bool = False


@dataclass
class Evaluation:
    """The results of a kick over scenarios (``results[i]`` is ``scenarios[i]``'s)."""

    kick: KickInfo
    scenarios: list[Scenario]
    results: list[EpisodeResult | None]
    interrupted: bool = False

    def played(self) -> list[EpisodeResult]:
        """The episodes that were played (all of them unless interrupted)."""
        return [r for r in self.results if r is not None]

    def valid(self) -> list[EpisodeResult]:
        """The played episodes the physics guard accepted (kick statistics use these)."""
        return [r for r in self.played() if r.invalid is None]


@dataclass
class EngineSettings:
    """How episodes are played: workers, action noise, env changes (``make_env`` kwargs)."""

    workers: int = 2
    noise: float = 0.0  #: Gaussian action-noise std (0: the kick's own actions)
    env_kwargs: dict = field(default_factory=dict)


def held_out(n: int, first_seed: int = HELD_OUT_SEED) -> list[Scenario]:
    """``n`` scenarios with consecutive seeds, everything else drawn from the seed."""
    return [Scenario(first_seed + i) for i in range(n)]


def grid(values_a: Iterable[float], values_b: Iterable[float], per_cell: int,
         first_seed: int, make: Callable[[int, float, float], Scenario]) -> list[Scenario]:
    """``per_cell`` scenarios for every (a, b) of the grid; seeds consecutive from ``first_seed``,
    ``make(seed, a, b)`` builds each."""
    out, seed = [], first_seed
    for a in values_a:
        for b in values_b:
            for _ in range(per_cell):
                out.append(make(seed, float(a), float(b)))
                seed += 1
    return out


def aim_grid(directions: Iterable[float], distances: Iterable[float], per_cell: int,
             first_seed: int = HELD_OUT_SEED) -> list[Scenario]:
    """Scenarios over desired direction x distance (a multi-directional kick's grid)."""
    return grid(directions, distances, per_cell, first_seed,
                lambda s, a, b: Scenario(s, direction_deg=a, distance=b))


def start_grid(xs: Iterable[float], ys: Iterable[float], per_cell: int,
               first_seed: int = HELD_OUT_SEED) -> list[Scenario]:
    """Scenarios over the torso's start (x, y) relative to the ball (a kickable-area map)."""
    return grid(xs, ys, per_cell, first_seed, lambda s, a, b: Scenario(s, start=(a, b)))


def kick_info(ref: str, robot: str | None = None, trust: bool = False) -> KickInfo:
    """Load ``ref`` once to learn its robot and task (a KicklabError if it does not load)."""
    from kicklab.kicks import kick_task, load_kick

    kick = load_kick(ref, robot, trust=trust)
    return KickInfo(ref, kick.robot, kick_task(kick), trust)


# --- one process's work ------------------------------------------------------------------
class _Player:
    """An env and a kick in one process; plays scenarios."""

    def __init__(self, info: KickInfo, settings: EngineSettings) -> None:
        from kicklab.env import make_env
        from kicklab.kicks import load_kick

        kwargs = dict(settings.env_kwargs)
        if info.task == "multidir":
            kwargs.setdefault("directions", EVAL_DIRECTIONS)
            kwargs.setdefault("distances", EVAL_DISTANCES)
        self.env = make_env(info.robot, info.task, **kwargs)
        self.kick = load_kick(info.ref, info.robot, trust=info.trust)
        self.noise = settings.noise

    def play(self, scenario: Scenario) -> EpisodeResult:
        """The episode of ``scenario``."""
        from kicklab.episodes import run_episode
        from kicklab.kicks import NoisyKick

        kick = self.kick
        if self.noise > 0:
            kick = NoisyKick(kick, self.noise, [scenario.seed, NOISE_KEY])
        return run_episode(self.env, kick, scenario.seed, options=scenario.options())

    def close(self) -> None:
        """Release the env."""
        self.env.close()


_PLAYER: _Player | BaseException | None = None


def _init_worker(info: KickInfo, settings: EngineSettings) -> None:
    """Build this process's player; a failure is kept and raised by the first episode (a
    pool whose initializer raises would restart the worker for ever)."""
    global _PLAYER
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    try:
        _PLAYER = _Player(info, settings)
    except Exception as e:  # noqa: BLE001 -- re-raised in the parent with the first episode
        _PLAYER = e


def _play_indexed(job: tuple[int, Scenario]) -> tuple[int, EpisodeResult]:
    if isinstance(_PLAYER, BaseException):
        raise _PLAYER
    index, scenario = job
    return index, _PLAYER.play(scenario)


def _play_here(info: KickInfo, scenarios: list[Scenario],
               settings: EngineSettings) -> Iterator[tuple[int, EpisodeResult]]:
    player = _Player(info, settings)
    try:
        for i, s in enumerate(scenarios):
            yield i, player.play(s)
    finally:
        player.close()


def _play_pool(info: KickInfo, scenarios: list[Scenario],
               settings: EngineSettings) -> Iterator[tuple[int, EpisodeResult]]:
    ctx = mp.get_context("forkserver")
    pool = ctx.Pool(settings.workers, initializer=_init_worker, initargs=(info, settings))
    try:
        yield from pool.imap_unordered(_play_indexed, enumerate(scenarios), chunksize=1)
        pool.close()
    finally:
        pool.terminate()
        pool.join()


def evaluate(info: KickInfo, scenarios: list[Scenario], settings: EngineSettings | None = None,
             on_result: Callable[[int, EpisodeResult], None] | None = None) -> Evaluation:
    """Play ``info``'s kick over ``scenarios``; ``on_result(done, result)`` after each episode.

    With one worker (or one scenario) the episodes run in this process.  Ctrl-C stops the
    workers and returns the episodes played so far, ``interrupted`` set."""
    settings = settings or EngineSettings()
    if settings.workers < 1:
        raise ValueError("workers must be >= 1")
    results: list[EpisodeResult | None] = [None] * len(scenarios)
    play = _play_here if settings.workers == 1 or len(scenarios) <= 1 else _play_pool
    done, interrupted = 0, False
    try:
        for index, result in play(info, scenarios, settings):
            results[index] = result
            done += 1
            if on_result is not None:
                on_result(done, result)
    except KeyboardInterrupt:
        interrupted = True
    return Evaluation(info, list(scenarios), results, interrupted)
