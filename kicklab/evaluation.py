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
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field

import numpy as np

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
    leg: str = "right"  #: the kicking leg: the env is the mirror image for "left"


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
    from kicklab.mirror import kick_leg

    kick = load_kick(ref, robot, trust=trust)
    return KickInfo(ref, kick.robot, kick_task(kick), trust, kick_leg(kick))


# --- one process's work ------------------------------------------------------------------
#: a player forgets the kicks it loaded beyond this many (a search's candidates pass by)
KICK_CACHE = 16


@dataclass(frozen=True)
class Trial:
    """One episode of a batch: a kick, its scenario and the env's ``make_env`` settings."""

    kick: KickInfo
    scenario: Scenario
    env_kwargs: Mapping = field(default_factory=dict)


@dataclass
class TrialResults:
    """The results of a batch (``results[i]`` is ``trials[i]``'s; None if not played)."""

    trials: list[Trial]
    results: list[EpisodeResult | None]
    interrupted: bool = False

    def of(self, indices: range | list[int]) -> list[EpisodeResult]:
        """The played results of some trials, in their order."""
        return [r for r in (self.results[i] for i in indices) if r is not None]


def trials_for(kick: KickInfo, scenarios: list[Scenario], env_kwargs: Mapping | None = None
               ) -> list[Trial]:
    """One trial per scenario of one kick, all in envs of the same settings."""
    return [Trial(kick, s, dict(env_kwargs or {})) for s in scenarios]


def env_settings(info: KickInfo, env_kwargs: Mapping | None = None) -> dict:
    """The ``make_env`` settings of a kick's episodes: the evaluation band for a
    multi-directional kick and the kick's leg, unless ``env_kwargs`` say otherwise."""
    kwargs = dict(env_kwargs or {})
    if info.task == "multidir":
        kwargs.setdefault("directions", EVAL_DIRECTIONS)
        kwargs.setdefault("distances", EVAL_DISTANCES)
    kwargs.setdefault("leg", info.leg)
    return kwargs


class Player:
    """The envs and kicks of one process, made when first needed; plays episodes.

    One env per (robot, task, settings) and each kick loaded once, so a batch of many
    candidate kicks or env settings costs one process start, not one per kick."""

    def __init__(self, noise: float = 0.0) -> None:
        self.noise = noise
        self.envs: dict[str, object] = {}
        self.kicks: dict[KickInfo, object] = {}

    def env(self, info: KickInfo, env_kwargs: Mapping | None = None):
        """The env of a kick's robot, task and settings (``env_settings``)."""
        from kicklab.env import make_env

        kwargs = env_settings(info, env_kwargs)
        key = repr((info.robot, info.task, sorted(kwargs.items())))
        if key not in self.envs:
            self.envs[key] = make_env(info.robot, info.task, **kwargs)
        return self.envs[key]

    def kick(self, info: KickInfo):
        """The kick of ``info``, loaded once."""
        from kicklab.kicks import load_kick

        if info not in self.kicks:
            if len(self.kicks) >= KICK_CACHE:
                self.kicks.pop(next(iter(self.kicks)))
            self.kicks[info] = load_kick(info.ref, info.robot, trust=info.trust)
        return self.kicks[info]

    def play(self, trial: Trial, on_cycle=None) -> EpisodeResult:
        """The episode of one trial (``on_cycle`` sees every cycle, as in ``run_episode``);
        a walk-in that never reaches a kick trigger is an invalid result."""
        from kicklab.env import NoKickTrigger
        from kicklab.episodes import run_episode
        from kicklab.kicks import NoisyKick

        kick, scenario = self.kick(trial.kick), trial.scenario
        if self.noise > 0:
            kick = NoisyKick(kick, self.noise, [scenario.seed, NOISE_KEY])
        env = self.env(trial.kick, trial.env_kwargs)
        try:
            return run_episode(env, kick, scenario.seed, on_cycle, options=scenario.options())
        except NoKickTrigger:
            return no_trigger_result(scenario)

    def close(self) -> None:
        """Release the envs."""
        for env in self.envs.values():
            env.close()
        self.envs.clear()


#: ``EpisodeResult.invalid`` of a scenario whose walk-in never reached a kick trigger
NO_TRIGGER = "no kick trigger (the walk-in fell or never triggered)"


def no_trigger_result(scenario: Scenario) -> EpisodeResult:
    """The (invalid) result of a scenario whose walk-in never reached a kick trigger."""
    nan = float("nan")
    start = scenario.start if scenario.start is not None else (nan, nan)
    return EpisodeResult(scenario.seed, nan, nan, False, 0, np.full(2, nan), nan, {},
                         nan if scenario.direction_deg is None else scenario.direction_deg,
                         nan if scenario.distance is None else scenario.distance,
                         np.array(start, dtype=float), NO_TRIGGER)


_PLAYER: Player | None = None


def _init_worker(noise: float) -> None:
    global _PLAYER
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    _PLAYER = Player(noise)


def _play_indexed(job: tuple[int, Trial]) -> tuple[int, EpisodeResult]:
    index, trial = job
    return index, _PLAYER.play(trial)


def play_trials(trials: list[Trial], workers: int = 2, noise: float = 0.0,
                on_result: Callable[[int, EpisodeResult], None] | None = None) -> TrialResults:
    """Play every trial; ``on_result(done, result)`` after each episode.

    One worker (or one trial) plays in this process.  Ctrl-C stops the workers and returns
    what was played so far, ``interrupted`` set."""
    if workers < 1:
        raise ValueError("workers must be >= 1")
    with TrialPool(1 if len(trials) <= 1 else workers, noise) as pool:
        return pool.play(trials, on_result)


class TrialPool:
    """Worker processes kept across batches: a search plays one batch per generation, and
    each pool start costs every worker its imports and env builds.  With one worker the
    episodes run in this process.  Close it (or use it as a context manager)."""

    def __init__(self, workers: int = 2, noise: float = 0.0) -> None:
        if workers < 1:
            raise ValueError("workers must be >= 1")
        self.workers, self.noise = workers, noise
        self._pool = None
        self._player = Player(noise) if workers == 1 else None

    def _results(self, trials: list[Trial]) -> Iterator[tuple[int, EpisodeResult]]:
        if self._player is not None:
            return ((i, self._player.play(t)) for i, t in enumerate(trials))
        if self._pool is None:
            self._pool = mp.get_context("forkserver").Pool(
                self.workers, initializer=_init_worker, initargs=(self.noise,))
        return self._pool.imap_unordered(_play_indexed, enumerate(trials), chunksize=1)

    def play(self, trials: list[Trial],
             on_result: Callable[[int, EpisodeResult], None] | None = None) -> TrialResults:
        """Play one batch, as ``play_trials`` does; after a Ctrl-C (``interrupted``) the
        workers are stopped and the next batch starts new ones."""
        results: list[EpisodeResult | None] = [None] * len(trials)
        done, interrupted = 0, False
        try:
            for index, result in self._results(list(trials)):
                results[index] = result
                done += 1
                if on_result is not None:
                    on_result(done, result)
        except KeyboardInterrupt:
            interrupted = True
            self._stop_workers()
        return TrialResults(list(trials), results, interrupted)

    def _stop_workers(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None

    def close(self) -> None:
        """Stop the workers (or release this process's envs)."""
        self._stop_workers()
        if self._player is not None:
            self._player.close()

    def __enter__(self) -> TrialPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def play_kicks(kicks: list[KickInfo], scenarios: list[Scenario], env_kwargs: Mapping | None = None,
               workers: int = 2, noise: float = 0.0,
               on_result: Callable[[int, EpisodeResult], None] | None = None
               ) -> tuple[list[list[EpisodeResult]], bool]:
    """Every kick over the same scenarios in one batch: (results per kick, interrupted)."""
    trials = [t for k in kicks for t in trials_for(k, scenarios, env_kwargs)]
    out = play_trials(trials, workers, noise, on_result)
    n = len(scenarios)
    return [out.of(range(k * n, (k + 1) * n)) for k in range(len(kicks))], out.interrupted


def evaluate(info: KickInfo, scenarios: list[Scenario], settings: EngineSettings | None = None,
             on_result: Callable[[int, EpisodeResult], None] | None = None) -> Evaluation:
    """Play ``info``'s kick over ``scenarios``; ``on_result(done, result)`` after each episode.

    With one worker (or one scenario) the episodes run in this process.  Ctrl-C stops the
    workers and returns the episodes played so far, ``interrupted`` set."""
    settings = settings or EngineSettings()
    out = play_trials(trials_for(info, scenarios, settings.env_kwargs), settings.workers,
                      settings.noise, on_result)
    return Evaluation(info, list(scenarios), out.results, out.interrupted)
