"""A series of paired games between kick A's team and kick B's team, on worker processes.

Each seed is played twice with sides swapped: in the first game team A starts on the left
and kicks off, in the second team B does, both from the same random stream.  Two teams of
the same kick therefore play the same game twice, mirrored, and every pair ends level;
any difference within a pair comes from the kicks.  Ctrl-C returns the games played.
"""

from __future__ import annotations

import multiprocessing as mp
import signal
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass

from kicklab.duel.game import play_game, team_kicks
from kicklab.duel.kickmodel import KickModel
from kicklab.duel.params import GameParams

#: a series' game seeds: ``seed * SEED_STRIDE + pair``
SEED_STRIDE = 1_000_003


@dataclass(frozen=True)
class DuelGame:
    """One game of a series, from team A's and team B's side."""

    seed: int
    game: int  #: 0: A starts on the left and kicks off; 1: B does
    a_side: str  #: "left" or "right" in the first half
    goals_a: int
    goals_b: int
    kicks_a: int
    kicks_b: int
    shots_a: int
    shots_b: int
    falls_a: int
    falls_b: int
    contests: int

    @property
    def difference(self) -> int:
        """Goals of A minus goals of B."""
        return self.goals_a - self.goals_b

    def row(self) -> dict:
        """The game as a ``games.csv`` row."""
        return asdict(self)


def teams(params: GameParams, a_players: int | None = None) -> tuple[tuple[int, ...], ...]:
    """(team A's, team B's) kick per player: kick 0 is A's, 1 is B's; A's first
    ``a_players`` players (all if None) use A's kick, the rest B's."""
    return (team_kicks(params.players, 0, 1, a_players),
            team_kicks(params.players, 1, 1))


def play_duel_game(seed: int, game: int, models: Sequence[KickModel], params: GameParams,
                   a_players: int | None = None) -> DuelGame:
    """Game ``game`` (0 or 1) of the pair of ``seed``."""
    team_a, team_b = teams(params, a_players)
    a = 0 if game == 0 else 1  # A's index in the game's (left, right) teams
    r = play_game(seed, (team_a, team_b) if a == 0 else (team_b, team_a), models, params)
    b = 1 - a
    return DuelGame(seed, game, "left" if a == 0 else "right", r.goals[a], r.goals[b],
                    r.kicks[a], r.kicks[b], r.shots[a], r.shots[b], r.falls[a], r.falls[b],
                    r.contests)


def schedule(games: int, seed: int = 0, paired: bool = True) -> list[tuple[int, int]]:
    """The (seed, game) of the first ``games`` games of a series (pairs in turn); unpaired,
    each game of a pair has a seed of its own (no common random stream: a kick against
    itself then plays two different games)."""
    return [(seed * SEED_STRIDE + (k // 2 if paired else k), k % 2) for k in range(games)]


_SETUP: tuple | None = None


def _init(models, params, a_players) -> None:
    global _SETUP
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    _SETUP = (models, params, a_players)


def _play_job(job: tuple[int, int]) -> DuelGame:
    models, params, a_players = _SETUP
    return play_duel_game(*job, models, params, a_players)


def _here(jobs, models, params, a_players) -> Iterator[DuelGame]:
    for seed, game in jobs:
        yield play_duel_game(seed, game, models, params, a_players)


def _pool(jobs, models, params, a_players, workers: int) -> Iterator[DuelGame]:
    pool = mp.get_context("forkserver").Pool(workers, initializer=_init,
                                              initargs=(models, params, a_players))
    try:
        yield from pool.imap(_play_job, jobs, chunksize=max(1, len(jobs) // (8 * workers)))
        pool.close()
    finally:
        pool.terminate()
        pool.join()


def play_series(models: Sequence[KickModel], games: int, seed: int = 0,
                params: GameParams | None = None, a_players: int | None = None,
                workers: int = 2, on_game: Callable[[DuelGame], None] | None = None,
                paired: bool = True) -> tuple[list[DuelGame], bool]:
    """(the games played, interrupted) of a series of ``games`` games, in schedule order;
    ``on_game`` hears each.  One worker (or few games) plays in this process.  ``paired``:
    the two games of a pair share their seed (``schedule``)."""
    params = params or GameParams()
    jobs = schedule(games, seed, paired)
    play = (_here(jobs, models, params, a_players) if workers == 1 or games < 8
            else _pool(jobs, models, params, a_players, workers))
    out: list[DuelGame] = []
    try:
        for g in play:
            out.append(g)
            if on_game is not None:
                on_game(g)
    except KeyboardInterrupt:
        return out, True
    return out, False
