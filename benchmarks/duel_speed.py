"""How long ``kicklab duel`` takes to play its games once the kicks' records are cached.

    python benchmarks/duel_speed.py [--a ppo] [--b keyframe] [--games 200] [--workers 2]

Target: 200 eleven-a-side games of 10 minutes in at most 5 minutes on 2 cores.  Measures
(or reads from the cache) both kicks' records first, then times the series alone: the pool
start included, the physics measurement not.
"""

from __future__ import annotations

import argparse
import time

from kicklab.duel import duel_kicks, models
from kicklab.duel.params import GameParams
from kicklab.duel.records import load_records
from kicklab.duel.series import play_series

TARGET_S, TARGET_GAMES = 300.0, 200


def main() -> None:
    """Print the seconds a series takes and the verdict against the target."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", default="ppo")
    ap.add_argument("--b", default="keyframe")
    ap.add_argument("--games", type=int, default=TARGET_GAMES)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    infos = duel_kicks(args.a, args.b)
    records = [load_records(i, workers=args.workers) for i in infos]
    params = GameParams()
    started = time.perf_counter()
    games, _ = play_series(models(infos, records, params), args.games, 0, params,
                           workers=args.workers)
    seconds = time.perf_counter() - started
    per_200 = seconds * TARGET_GAMES / len(games)
    print(f"{len(games)} games of {params.players} a side, {params.minutes:g} min, "
          f"{args.workers} workers: {seconds:.1f} s ({per_200:.1f} s per 200 games; "
          f"target {TARGET_S:.0f} s: {'met' if per_200 <= TARGET_S else 'missed'})")


if __name__ == "__main__":
    main()
