"""What the kick searches share: CMA-ES, candidate kick files, progress events, the file
a search writes (naming its base kick relative to itself)."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kicklab.episodes import EpisodeResult
from kicklab.errors import KicklabError
from kicklab.evaluation import KickInfo, Scenario, Trial, play_trials


@dataclass(frozen=True)
class Played:
    """Progress: ``done`` of ``total`` episodes of the current step (``stage``) played."""

    stage: str
    done: int
    total: int


@dataclass(frozen=True)
class Generation:
    """Progress: a CMA-ES generation ended."""

    evaluations: int
    best: float  #: the generation's best score
    overall: float  #: the best score so far


@dataclass(frozen=True)
class Candidate:
    """Progress: one candidate scored (searches that score candidates one by one)."""

    index: int
    score: float
    detail: str


Event = Played | Generation | Candidate
Report = Callable[[Event], None]


def quiet(_event: Event) -> None:
    """A report that ignores every event."""


class Interrupted(KicklabError):
    """Ctrl-C during a search: nothing is written."""


def check_counts(**counts: int) -> None:
    """Every count at least 1, else a KicklabError naming the option."""
    for name, n in counts.items():
        if n < 1:
            raise KicklabError(f"--{name.replace('_', '-')} must be >= 1, got {n}")


@contextmanager
def candidate_folder() -> Iterator[Path]:
    """A temporary folder for candidate kick files, removed afterwards."""
    with tempfile.TemporaryDirectory(prefix="kicklab-tune-") as tmp:
        yield Path(tmp)


def base_ref(kick_ref: str, folder: Path | None = None) -> str:
    """How a kick file in ``folder`` names the base ``kick_ref``: a bundled name as it is, a
    path relative to ``folder`` (absolute when ``folder`` is None)."""
    from kicklab.kicks import bundled_kicks

    path = Path(kick_ref)
    if not path.exists():
        return kick_ref
    named = {p.resolve(): name for name, p in bundled_kicks().items()}
    if path.resolve() in named:  # a bundled kick's own file: its name
        return named[path.resolve()]
    if folder is None:
        return str(path.resolve())
    return os.path.relpath(path.resolve(), Path(folder).resolve())


def write_candidate(folder: Path, index: int, text: str, suffix: str = ".toml") -> str:
    """Write one candidate kick file; its path."""
    path = folder / f"candidate-{index:05d}{suffix}"
    path.write_text(text)
    return str(path)


def play_groups(groups: Sequence[tuple[KickInfo, Sequence[Scenario], dict]], workers: int,
                report: Report, stage: str) -> list[list[EpisodeResult]]:
    """Each (kick, scenarios, env settings) group's results, all in one batch."""
    trials = [Trial(info, s, kwargs) for info, scenarios, kwargs in groups for s in scenarios]
    total = len(trials)
    out = play_trials(trials, workers,
                      on_result=lambda done, _r: report(Played(stage, done, total)))
    if out.interrupted:
        raise Interrupted(f"interrupted during {stage}; nothing written")
    results, k = [], 0
    for _, scenarios, _ in groups:
        results.append(out.results[k:k + len(scenarios)])
        k += len(scenarios)
    return results


def cma_search(x0, sigma: float, seed: int, evals: int,
               scores_of: Callable[[list[np.ndarray]], list[float]], report: Report,
               popsize: int | None = None, bounds: tuple[float, float] | None = None,
               ) -> tuple[np.ndarray, float, np.ndarray]:
    """Maximise by CMA-ES: ``scores_of(candidates)`` gives one score per candidate.  Reports
    each generation; returns (best candidate seen, its score, the final CMA-ES mean)."""
    import cma

    opts: dict = {"seed": seed, "maxfevals": evals, "verbose": -9}
    if popsize:
        opts["popsize"] = popsize
    if bounds:
        opts.update(bounds=list(bounds), tolflatfitness=1000)
    es = cma.CMAEvolutionStrategy(np.asarray(x0, dtype=float), sigma, opts)
    best, best_score = np.asarray(x0, dtype=float), -np.inf
    while not es.stop():
        xs = es.ask()
        scores = list(scores_of(xs))
        es.tell(xs, [-s for s in scores])
        k = int(np.argmax(scores))
        if scores[k] > best_score:
            best, best_score = np.array(xs[k]), scores[k]
        report(Generation(es.countevals, scores[k], best_score))
    return best, best_score, np.asarray(es.result.xfavorite)
