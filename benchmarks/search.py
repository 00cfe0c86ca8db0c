"""What the CMA-ES kick searches (``tune_reach``, ``tune_aim``) share: their common options
and how they write a kick file that names its base kick and the command that made it."""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from pathlib import Path


def add_search_options(ap: argparse.ArgumentParser, *, evals: int, episodes: int,
                       test_episodes: int, sigma: float, seed: int, name: str) -> None:
    """--evals, --episodes, --test-episodes, --sigma, --seed, --name and --out, with defaults."""
    ap.add_argument("--evals", type=int, default=evals, help="CMA-ES evaluations in all")
    ap.add_argument("--episodes", type=int, default=episodes, help="episodes per candidate")
    ap.add_argument("--test-episodes", type=int, default=test_episodes,
                    help="held-out episodes for before and after")
    ap.add_argument("--sigma", type=float, default=sigma, help="CMA-ES initial step size")
    ap.add_argument("--seed", type=int, default=seed, help="CMA-ES seed")
    ap.add_argument("--name", default=name, help="the written kick's name")
    ap.add_argument("--out", default="", help="write the kick file here")


def search_options_ok(args: argparse.Namespace) -> bool:
    """Counts at least 1 and a positive step size."""
    return min(args.evals, args.episodes, args.test_episodes) >= 1 and args.sigma > 0


def write_kick_file(out: str, kick_ref: str, module: str, text_for) -> None:
    """Write ``text_for(base_ref, made_by)`` to ``out``: ``base_ref`` is ``kick_ref`` relative
    to the file's folder when it is a path (as the reader resolves it), ``made_by`` this
    command line."""
    path = Path(out)
    base_ref = Path(kick_ref)
    if base_ref.exists():
        base_ref = Path(os.path.relpath(base_ref.resolve(), path.resolve().parent))
    made_by = f"python -m benchmarks.{module} " + shlex.join(sys.argv[1:])
    path.write_text(text_for(str(base_ref), made_by))
    print(f"wrote {path}")


def cma_search(x0, sigma: float, seed: int, evals: int, scores_of, popsize: int | None = None):
    """Maximise by CMA-ES: ``scores_of(candidates)`` gives one score per candidate.  Prints
    each generation's best; returns (best candidate seen, its score, the final CMA-ES mean)."""
    import cma
    import numpy as np

    opts = {"seed": seed, "maxfevals": evals, "verbose": -9}
    if popsize:
        opts["popsize"] = popsize
    es = cma.CMAEvolutionStrategy(np.asarray(x0, dtype=float), sigma, opts)
    best, best_score = np.asarray(x0, dtype=float), -np.inf
    while not es.stop():
        xs = es.ask()
        scores = list(scores_of(xs))
        es.tell(xs, [-s for s in scores])
        k = int(np.argmax(scores))
        if scores[k] > best_score:
            best, best_score = np.array(xs[k]), scores[k]
        print(f"  evaluations {es.countevals}: generation best {scores[k]:.2f}, "
              f"overall {best_score:.2f}", flush=True)
    return best, best_score, np.asarray(es.result.xfavorite)
