"""Pick a run's kick among its checkpoint kicks, on monitoring seeds.

A PPO policy's mean action moves with every update, and so does the deterministic kick:
ten minutes of training can move its falls by several points.  ``kicklab train`` keeps each
checkpoint's kick in ``RUN/kicks/``; ``score_checkpoints`` plays each of them (the last
``last`` only, if given) on the same monitoring seeds (``MONITOR_SEED`` upward, disjoint
from the held-out band) and ``pick`` names the highest mean reward among the kicks whose
falls are within a bound (by default the falls target of the run's task).  The pick's
monitoring figures owe part of their height to the pick: measure it once on held-out seeds.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from kicklab.episodes import EpisodeResult
from kicklab.errors import KicklabError
from kicklab.evaluation import MONITOR_SEED, KickInfo, held_out, kick_info, play_kicks
from kicklab.kickfile import read_kick_file
from kicklab.kickstats import Summary, summarise
from kicklab.runs import RunFolder, run_folder

#: falls target per task, percent of kicks
FALLS_TARGET = {"straight": 7.0, "multidir": 10.0}


@dataclass(frozen=True)
class Checkpoint:
    """One kept checkpoint kick and its figures on the monitoring seeds."""

    path: Path
    update: int
    hours: float
    summary: Summary


def checkpoint_kicks(run: str | Path, last: int = 0) -> list[Path]:
    """The run's kept checkpoint kicks, oldest first (the last ``last`` if > 0)."""
    if not Path(run).is_dir():
        raise KicklabError(f"no run folder {run}")
    kicks = run_folder(run).kept_kicks()
    kicks = kicks[-last:] if last > 0 else kicks
    if not kicks:
        raise KicklabError(f"{run} keeps no checkpoint kicks (no kicks/update-*.kick or "
                           "kicks/gen-*.toml)")
    return kicks


def run_kick_info(kicks: Sequence[Path]) -> list[KickInfo]:
    """The engine's view of each kick (all of the newest one's robot and task)."""
    newest = kick_info(str(kicks[-1]))
    return [replace(newest, ref=str(p)) for p in kicks]


def default_max_falls(task: str) -> float:
    """The falls bound of the pick for a task, percent."""
    return FALLS_TARGET[task]


def _metrics(path: Path) -> tuple[int, float]:
    """(update, training hours) a trained kick file records; zeros for other kick files."""
    if path.suffix == ".toml" and path.name.startswith("gen-"):  # a CMA-ES run's
        return _generation_metrics(path)
    if path.suffix != ".kick":
        return 0, 0.0
    metrics = read_kick_file(path)[1].get("metrics", {})
    return int(metrics.get("update", 0)), float(metrics.get("wall_s", 0)) / 3600


def _generation_metrics(path: Path) -> tuple[int, float]:
    """(generation, training hours) of a CMA-ES run's kept kick, from the run's metrics."""
    generation = int(path.name.split("-")[1].split(".")[0])
    rows = [r for r in RunFolder(path.parent.parent).metrics() if r["update"] == generation]
    return generation, (rows[0]["wall_s"] / 3600 if rows else 0.0)


def score_checkpoints(kicks: Sequence[Path], n: int = 300, first_seed: int = MONITOR_SEED,
                      workers: int = 2,
                      on_result: Callable[[int, EpisodeResult], None] | None = None
                      ) -> tuple[list[Checkpoint], bool]:
    """Every kick on the same ``n`` seeds from ``first_seed``: (checkpoints, interrupted)."""
    infos = run_kick_info(kicks)
    per_kick, interrupted = play_kicks(infos, held_out(n, first_seed), workers=workers,
                                       on_result=on_result)
    multidir = infos[-1].task == "multidir"
    out = [Checkpoint(Path(p), *_metrics(Path(p)), summarise(r, multidir))
           for p, r in zip(kicks, per_kick) if len(r) == n]
    return out, interrupted


def pick(summaries: Sequence[Summary], max_falls: float) -> int | None:
    """Index of the highest mean reward among the summaries with falls <= ``max_falls``
    percent; None if none (the first wins ties)."""
    # falls are 100 * k / n: 21 of 300 is 7.000000000000001, which is 7%
    ok = [i for i, s in enumerate(summaries) if s.falls_per_100 <= max_falls + 1e-9]
    return max(ok, key=lambda i: summaries[i].reward_mean) if ok else None
