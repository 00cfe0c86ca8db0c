"""``kicklab train --algo cmaes``: the genetic baseline, CMA-ES over a keyframe kick.

``train_genetic`` reads top to bottom like PPO's ``train_run``: per generation CMA-ES (the
``cma`` package) proposes ``popsize`` genomes (``kicklab.genetic``); each is written as a
keyframe kick file and played, together with the distribution's centre, on the same
``cma_episodes`` random starts of the straight task, with the profile's reward and physics,
on a pool of worker processes kept for the whole run; CMA-ES is told each candidate's mean
episode reward; a metrics row is logged.  The run folder is PPO's (``kicklab.runs``):
``profile.toml``, ``command.txt``, ``seed``, ``metrics.csv`` (one row per generation),
``curve.png``, ``train.log``; the kick is ``kick.toml``, the centre of the distribution (a
candidate's best score on a few starts is biased upward; the centre is what the search
believes in), kept per checkpoint as ``kicks/gen-NNNNN.toml``.

The checkpoint ``checkpoints/latest.npz`` holds arrays and one JSON string and is read with
``allow_pickle=False``: the start vector, every generation's scores and the last candidates.
A resume rebuilds CMA-ES from the seed and tells it the stored scores again, generation by
generation; CMA-ES draws its samples from a generator of its own seeded by the profile, so
the rebuilt state is the saved one exactly (the last candidates are compared to make sure).
Ctrl-C or SIGTERM ends the current generation, then saves.
"""

from __future__ import annotations

import json
import logging
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from kicklab import atomic
from kicklab.errors import KicklabError
from kicklab.evaluation import KickInfo, Scenario, Trial, TrialPool
from kicklab.genetic import Genome
from kicklab.profile import Profile
from kicklab.runs import RunFolder
from kicklab.scenario import KICK_CYCLES
from kicklab.training import Budget, stop_requests

CHECKPOINT = "checkpoints/latest.npz"
CANDIDATES = "candidates"  #: the folder of a generation's candidate kick files
#: an offset keeping CMA-ES's own generator apart from the env seeds
CMA_SEED_KEY = 0x636D61


class GeneticRun(RunFolder):
    """A CMA-ES run's folder: PPO's layout with a keyframe kick and an array checkpoint."""

    checkpoint_file = CHECKPOINT
    kick_file = "kick.toml"
    kept_pattern = "gen-*.toml"

    @classmethod
    def create(cls, root: str | Path, name: str, profile: Profile, command: str,
               trust: bool = False) -> GeneticRun:
        """A new CMA-ES run folder; its init kick (if any) is checked first."""
        if profile.algo != "cmaes":
            raise KicklabError(f"profile {profile.name!r} has algo {profile.algo!r}; "
                               "give --algo cmaes")
        start_vector(profile, Genome(profile.robot, profile.keyframes), None)
        return super().create(root, name, profile, command, trust)

    def latest_checkpoint(self) -> dict | None:
        """The saved search state (arrays and counters), or None for a fresh run."""
        path = self.path / CHECKPOINT
        if not path.exists():
            return None
        try:
            with np.load(path, allow_pickle=False) as z:
                state = {k: z[k] for k in z.files}
            state["meta"] = json.loads(str(state["meta"]))
            return state
        except Exception:  # a corrupt file: say so instead of a traceback
            raise KicklabError(f"checkpoint {path} is corrupt and cannot be resumed; the "
                               f"run's kick file is {self.kick_path}") from None

    def spent(self) -> tuple[int, float] | None:
        """(steps, wall seconds) of the last checkpoint, or None for a fresh run."""
        state = self.latest_checkpoint()
        return None if state is None else (state["meta"]["steps"], state["meta"]["wall_s"])

    def save_state(self, search: Search, counters: Counters) -> None:
        """Write the checkpoint atomically."""
        meta = json.dumps({**asdict(counters), "cma": _cma_version(), "size": search.x0.size})
        scores = np.array(search.history, dtype=float).reshape(len(search.history),
                                                               search.popsize)
        arrays = {"x0": search.x0, "scores": scores,
                  "last_xs": np.array(search.last_xs, dtype=float),
                  "best_x": search.best_x, "meta": np.array(meta)}
        atomic.write_with(self.path / CHECKPOINT,
                          lambda tmp: _save_npz(tmp, arrays))

    def save_kick_text(self, text: str, generation: int, keep: bool) -> None:
        """Write ``kick.toml`` (and keep it as ``kicks/gen-NNNNN.toml``), atomically."""
        atomic.write_text(self.kick_path, text)
        if keep:
            dest = self.path / "kicks" / f"gen-{generation:05d}.toml"
            dest.parent.mkdir(exist_ok=True)
            atomic.write_text(dest, text)


def _save_npz(path: Path, arrays: dict) -> None:
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def _cma_version() -> str:
    import cma

    return str(cma.__version__)


@dataclass
class Counters:
    """What a resume continues."""

    generation: int = 0
    evaluations: int = 0
    episodes: int = 0
    steps: int = 0
    wall_s: float = 0.0
    best_reward: float = -math.inf


class Search:
    """CMA-ES over the unit cube with a sample generator of its own (so that a resume can
    rebuild it by telling it the same scores again)."""

    def __init__(self, x0: np.ndarray, profile: Profile) -> None:
        import cma

        self.x0 = np.asarray(x0, dtype=float)
        self.popsize = profile.popsize
        self._rng = np.random.default_rng([profile.seed, CMA_SEED_KEY])
        opts = {"popsize": profile.popsize, "bounds": [0.0, 1.0], "verbose": -9,
                "randn": lambda *shape: self._rng.standard_normal(shape),
                "tolfun": 0, "tolfunhist": 0, "tolflatfitness": 10**9, "tolx": 0,
                "tolstagnation": 10**9, "maxiter": 10**9}
        self.es = cma.CMAEvolutionStrategy(self.x0, profile.sigma0, opts)
        self.history: list[list[float]] = []
        self.last_xs: list[np.ndarray] = []
        self.best_x = self.x0.copy()

    def ask(self) -> list[np.ndarray]:
        """This generation's candidates."""
        self.last_xs = [np.asarray(x, dtype=float) for x in self.es.ask()]
        return self.last_xs

    def tell(self, scores: list[float]) -> None:
        """The candidates' scores (higher is better)."""
        self.es.tell(self.last_xs, [-s for s in scores])
        self.history.append([float(s) for s in scores])

    @property
    def centre(self) -> np.ndarray:
        """The distribution's centre, inside the cube."""
        return np.clip(np.asarray(self.es.result.xfavorite, dtype=float), 0.0, 1.0)

    @property
    def sigma(self) -> float:
        """The current step size."""
        return float(self.es.sigma)

    def replay(self, state: dict) -> None:
        """Rebuild the saved state: tell the stored scores again; the last candidates must
        come out as saved, else a ``KicklabError``."""
        if not np.allclose(state["x0"], self.x0):
            raise KicklabError("--resume: the run's start kick changed since the checkpoint")
        for scores in state["scores"]:
            self.ask()
            self.tell(list(scores))
        self.best_x = np.asarray(state["best_x"], dtype=float)
        if len(state["scores"]) and not np.allclose(np.array(self.last_xs), state["last_xs"]):
            raise KicklabError(f"--resume: CMA-ES did not rebuild the saved state (checkpoint "
                               f"made with cma {state['meta'].get('cma')}, this is "
                               f"{_cma_version()})")


@dataclass
class GenerationStats:
    """One row of a CMA-ES run's metrics.csv: the state after a generation."""

    update: int  #: the generation (named as PPO's updates, for the shared curve and view)
    evaluations: int
    steps: int
    episodes: int
    wall_s: float
    episodes_per_s: float
    mean_reward: float  #: the centre kick's mean reward on the generation's starts
    mean_distance: float  #: ... its mean distance (m)
    falls_per_100: float  #: ... its falls
    population_reward: float  #: the candidates' mean score
    best_reward: float  #: the generation's best candidate score
    best_so_far: float
    invalid_per_100: float  #: episodes the physics guard rejected, of all played
    sigma: float
    dropped_episodes: int = 0
    restarts: int = 0

    def row(self) -> dict[str, float]:
        """Flat dict for the CSV."""
        return asdict(self)


# --- one generation ------------------------------------------------------------------------
def bank_uses(profile: Profile) -> int:
    """Plays of one saved walk-in: every candidate and the centre start from it."""
    return max(profile.popsize + 1, profile.start_state_uses)


def generation_scenarios(profile: Profile, generation: int) -> list[Scenario]:
    """The starts every candidate of a generation plays (fresh each generation).  Their
    seeds lie ``bank_uses`` apart, so each names a walk-in of its own (the env's start-state
    bank shares one walk-in among ``uses`` consecutive seeds)."""
    uses = bank_uses(profile)
    first = (profile.seed * 1_000_003 // uses + generation * profile.cma_episodes) * uses
    return [Scenario(first + j * uses) for j in range(profile.cma_episodes)]


def candidate_score(results: list) -> float:
    """A candidate's mean episode reward; an episode without a kick trigger counts as the
    worst reward seen, so no candidate gains by it (none if every episode lacked one)."""
    rewards = [r.reward for r in results if r is not None and math.isfinite(r.reward)]
    return float(np.mean(rewards)) if rewards else -1e3


def env_kwargs(profile: Profile) -> dict:
    """The env settings of a candidate's episodes: the profile's, less robot and task, with
    a start-state bank."""
    kwargs = profile.env_kwargs()
    kwargs.pop("robot")
    kwargs.pop("task")
    # each start's walk-in to the trigger is simulated once per worker and restored for the
    # other candidates (kicklab.startbank): it is most of an episode's cost, and the same
    # for every candidate of a generation
    kwargs["start_state_uses"] = bank_uses(profile)
    return kwargs


def play_generation(pool: TrialPool, folder: Path, genome: Genome, xs: list[np.ndarray],
                    profile: Profile, generation: int, on_played=None):
    """Play every candidate and the centre (last) on the generation's starts; the results
    per kick, and whether a Ctrl-C cut the batch short."""
    scenarios = generation_scenarios(profile, generation)
    kwargs = env_kwargs(profile)
    trials = []
    for i, x in enumerate(xs):
        path = folder / f"g{generation:05d}-{i:03d}.toml"
        path.write_text(genome.to_toml(x, name=path.stem))
        info = KickInfo(str(path), genome.robot, "straight")
        trials += [Trial(info, s, kwargs) for s in scenarios]
    out = pool.play(trials, on_played)
    n = len(scenarios)
    return [out.results[k * n:(k + 1) * n] for k in range(len(xs))], out.interrupted


def generation_stats(counters: Counters, per_kick: list, search: Search, scores: list[float],
                     played_s: float) -> GenerationStats:
    """The metrics row of a generation (the centre's episodes are the last group)."""
    centre = [r for r in per_kick[-1] if r is not None]
    every = [r for group in per_kick for r in group if r is not None]
    valid = [r for r in centre if r.invalid is None]
    dist = float(np.mean([r.distance for r in valid])) if valid else math.nan
    return GenerationStats(
        counters.generation, counters.evaluations, counters.steps, counters.episodes,
        round(counters.wall_s, 1), len(every) / max(played_s, 1e-9),
        candidate_score(centre), dist,
        100.0 * float(np.mean([r.fell for r in centre])) if centre else math.nan,
        float(np.mean(scores[:-1])), float(max(scores[:-1])), counters.best_reward,
        100.0 * float(np.mean([r.invalid is not None for r in every])) if every else 0.0,
        search.sigma)


# --- the run -------------------------------------------------------------------------------
def start_vector(profile: Profile, genome: Genome, log: logging.Logger | None) -> np.ndarray:
    """The search's start: the ``init`` keyframe kick's keyframes, or the stand pose."""
    if not profile.init:
        return genome.from_stand()
    from kicklab.kicks import load_kick
    from kicklab.kicks.keyframe import KeyframeKick

    kick = load_kick(profile.init, profile.robot)
    if not isinstance(kick, KeyframeKick):
        raise KicklabError(f"--init {profile.init}: algo cmaes starts from a keyframe kick "
                           "(a .toml of phases), not a trained policy")
    x0, notes = genome.from_kick(kick, profile.init)
    for note in notes if log is not None else ():
        log.warning("--init %s: %s", profile.init, note)
    return x0


@dataclass
class Trainer:
    """The state a CMA-ES run carries from generation to generation."""

    run: GeneticRun
    profile: Profile
    genome: Genome
    search: Search
    counters: Counters
    log: logging.Logger

    def kick_text(self) -> str:
        """The centre's kick file, with how it was made."""
        made_by = (f"{' ; '.join(self.run.commands())} (seed {self.profile.seed}, generation "
                   f"{self.counters.generation}, {self.counters.evaluations} evaluations, "
                   f"{self.counters.wall_s / 60:.1f} min)")
        return self.genome.to_toml(self.search.centre, name=self.run.path.name, made_by=made_by,
                                   description="CMA-ES keyframe kick: the search's centre")

    def save(self) -> None:
        """Checkpoint, kick file and curve."""
        self.run.save_state(self.search, self.counters)
        self.run.save_kick_text(self.kick_text(), self.counters.generation,
                                self.profile.keep_kicks)
        self.run.plot()

    def generation(self, pool: TrialPool, folder: Path) -> GenerationStats | None:
        """Play and tell one generation; None when a Ctrl-C cut it short."""
        xs = self.search.ask()
        started = time.monotonic()
        per_kick, cut = play_generation(pool, folder, self.genome, [*xs, self.search.centre],
                                        self.profile, self.counters.generation)
        if cut:
            return None
        scores = [candidate_score(r) for r in per_kick]
        self.search.tell(scores[:-1])
        self._count(per_kick, xs, scores, time.monotonic() - started)
        return generation_stats(self.counters, per_kick, self.search, scores,
                                time.monotonic() - started)

    def _count(self, per_kick, xs, scores, seconds: float) -> None:
        c = self.counters
        k = int(np.argmax(scores[:-1]))
        if scores[k] > c.best_reward:
            c.best_reward, self.search.best_x = scores[k], np.array(xs[k])
        played = sum(r is not None for group in per_kick for r in group)
        c.generation += 1
        c.evaluations += len(xs)
        c.episodes += played
        c.steps += played * KICK_CYCLES
        c.wall_s += seconds


def _trainer(run: GeneticRun, log: logging.Logger) -> Trainer:
    profile = run.profile()
    genome = Genome(profile.robot, profile.keyframes)
    search = Search(start_vector(profile, genome, log), profile)
    counters = Counters()
    state = run.latest_checkpoint()
    if state is not None:
        search.replay(state)
        counters = Counters(**{k: state["meta"][k] for k in asdict(Counters())})
        run.truncate_metrics(counters.generation)
        log.info("resumed at generation %d, %d evaluations", counters.generation,
                 counters.evaluations)
    return Trainer(run, profile, genome, search, counters, log)


def train_genetic(run: GeneticRun,
                  on_generation: Callable[[GenerationStats, float], None] | None = None,
                  ) -> tuple[GenerationStats | None, bool]:
    """Run (or resume) CMA-ES until the budget is spent or a stop; (last stats, stopped)."""
    log = run.logger()
    t = _trainer(run, log)
    budget = Budget(t.profile, t.counters.steps, t.counters.wall_s)
    stats, stopped, last_save = None, False, -math.inf  # the first generation saves
    log.info("CMA-ES: %d numbers, %d candidates a generation, %d starts each, %d workers",
             t.genome.size, t.profile.popsize, t.profile.cma_episodes, t.profile.workers)
    folder = run.path / CANDIDATES
    folder.mkdir(exist_ok=True)
    with stop_requests() as stop, TrialPool(t.profile.workers) as pool:
        while not budget.done(t.counters.steps, t.counters.wall_s):
            if stop():
                stopped = True
                break
            new = t.generation(pool, folder)
            if new is None:
                stopped = True
                break
            stats = new
            run.append_metrics(stats)
            if on_generation is not None:
                on_generation(stats, budget.eta_s(t.counters.steps, t.counters.wall_s))
            if time.monotonic() - last_save >= t.profile.checkpoint_minutes * 60:
                t.save()
                last_save = time.monotonic()
        stopped = stopped or stop()
    t.save()
    _clear(folder)
    log.info("%s at generation %d (%s)", "stopped" if stopped else "finished",
             t.counters.generation, budget.describe(t.counters.steps, t.counters.wall_s))
    return stats, stopped


def _clear(folder: Path) -> None:
    for p in folder.glob("*.toml"):
        p.unlink(missing_ok=True)
    try:
        folder.rmdir()
    except OSError:
        pass
