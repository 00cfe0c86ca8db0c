"""Duels: compare two kicks in games of otherwise identical teams, or in the kick challenge.

``records`` measures what each kick does in the physics world (cached per kick file);
``kickmodel`` turns records into the game's draws and timings; ``game`` plays one team-level
game on SimSpark's field; ``series`` plays paired games on worker processes; ``stats`` and
``report`` give the figures and files; ``challenge`` plays the magmaChallenge kick
challenge physically.
"""

from __future__ import annotations

from collections.abc import Sequence

from kicklab.errors import KicklabError
from kicklab.evaluation import KickInfo, kick_info

MODES = ("game", "challenge")


def duel_kicks(a: str, b: str, robot: str = "naotoe", trust: bool = False
               ) -> tuple[KickInfo, KickInfo]:
    """Both kicks' infos; a KicklabError for an unknown kick or one of another robot."""
    return kick_info(a, robot, trust), kick_info(b, robot, trust)


def check_counts(games: int, a_players: int | None, players: int) -> None:
    """A KicklabError unless ``games`` >= 1 and 0 <= ``a_players`` <= ``players``."""
    if games < 1:
        raise KicklabError(f"games must be >= 1, got {games}")
    if a_players is not None and not 0 <= a_players <= players:
        raise KicklabError(f"--a-players must be 0..{players} (the team's players), "
                           f"got {a_players}")


def band(info: KickInfo) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """A multi-directional kick's trained (directions, distances); None for a straight one."""
    from kicklab.duel.kickmodel import trained_band

    return trained_band(info.ref) if info.task == "multidir" else None


def models(infos: Sequence[KickInfo], records: Sequence, params) -> list:
    """The game's ``KickModel`` of each kick."""
    from kicklab.duel.kickmodel import kick_model

    out = []
    for info, rec in zip(infos, records):
        b = band(info)
        out.append(kick_model(rec, params, *b) if b else kick_model(rec, params))
    return out
