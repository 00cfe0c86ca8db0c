"""Does ``kicklab duel`` tell kicks apart, and only when they differ?

    python benchmarks/duel_sanity.py [--kick ppo] [--games 200] [--factor 0.5] [--workers 2]

Three series from the kick's cached records (measured first if need be):

* the kick against itself, the two games of each pair on seeds of their own (unpaired: with a
  shared seed a kick against itself plays the same game twice, mirrored) -- the game and the
  test: expected, no significant difference;
* the kick against itself, each team drawing from its own half of the records (even and odd
  rows) -- how much the records' own sampling noise moves a duel;
* the kick against ``cripple(records, factor)``, the same records with every ball
  displacement scaled by ``factor`` -- expected: the crippled kick loses significantly.

Prints goals per game, won/tied/lost and the paired test's p for each.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from kicklab.duel import band, duel_kicks
from kicklab.duel.kickmodel import kick_model
from kicklab.duel.params import GameParams
from kicklab.duel.records import cripple, load_records
from kicklab.duel.series import play_series
from kicklab.duel.stats import summarise


def line(name: str, games) -> str:
    """One series' figures."""
    s = summarise(games)
    g = s["goals_per_game"]
    return (f"{name}: {s['games']} games, goals per game {g['a']['mean']:.3f} vs "
            f"{g['b']['mean']:.3f}, won/tied/lost {s['won']}/{s['tied']}/{s['lost']}, "
            f"Wilcoxon p = {s['test']['p_value']:.3g} (sign test p = "
            f"{s['test']['sign_test_p']:.3g}): "
            + ("significant" if s["significant"] else "not significant"))


def main() -> None:
    """Play both series and print their figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kick", default="ppo")
    ap.add_argument("--games", type=int, default=200)
    ap.add_argument("--factor", type=float, default=0.5)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    info = duel_kicks(args.kick, args.kick)[0]
    rec = load_records(info, workers=args.workers)
    params = GameParams()
    extra = band(info) or ()
    even, odd = (replace(rec, table=rec.table[k::2]) for k in (0, 1))
    same = [kick_model(r, params, *extra) for r in (even, odd)]
    weak = [kick_model(r, params, *extra) for r in (rec, cripple(rec, args.factor))]
    whole = [kick_model(rec, params, *extra)] * 2
    print(line(f"{args.kick} vs {args.kick} (unpaired seeds)",
               play_series(whole, args.games, 0, params, workers=args.workers,
                           paired=False)[0]))
    print(line(f"{args.kick} (even records) vs {args.kick} (odd records)",
               play_series(same, args.games, 0, params, workers=args.workers)[0]))
    print(line(f"{args.kick} vs {args.kick} x {args.factor:g}",
               play_series(weak, args.games, 0, params, workers=args.workers)[0]))


if __name__ == "__main__":
    main()
