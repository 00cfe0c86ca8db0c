"""``kicklab duel A B``: compare two kicks in paired games of otherwise identical teams, or in
the kick challenge."""

from __future__ import annotations

import math
from dataclasses import asdict
from pathlib import Path

import click
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from kicklab.commands._options import robot_option, seed_option, trust_option, workers_option
from kicklab.errors import KicklabError

DEFAULT_GAMES, DEFAULT_ATTEMPTS = 200, 10


def _out_dir(out: Path | None, a: str, b: str, mode: str, force: bool) -> Path:
    name = f"duel-{Path(a).stem}-vs-{Path(b).stem}" + ("-challenge" if mode == "challenge" else "")
    out = out if out is not None else Path(name)
    if out.exists() and not out.is_dir():
        raise KicklabError(f"output {str(out)!r} is a file, not a folder")
    if out.exists() and any(out.iterdir()) and not force:
        raise KicklabError(f"output folder {str(out)!r} exists; pass --force to write into it")
    return out


def _progress(err: Console) -> Progress:
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TimeElapsedColumn(), TextColumn("[dim]Ctrl-C keeps what was played"),
                    console=err, transient=True)


def _records(infos, cache: Path | None, workers: int, err: Console) -> list:
    """Each kick's records, measured under a progress bar unless cached."""
    from kicklab.duel.records import RecordSpec, load_records

    out = []
    with _progress(err) as progress:
        for info in infos:
            n = RecordSpec().episodes(info.task)
            bar: list = []

            def seen(done, _r, info=info, n=n, bar=bar) -> None:
                if not bar:
                    bar.append(progress.add_task(f"measuring {info.ref} (first time)", total=n))
                progress.update(bar[0], completed=done)

            out.append(load_records(info, cache_dir=cache, workers=workers, on_result=seen,
                                    on_warning=lambda m: err.print(f"[yellow]warning:[/] {m}")))
    for r in out:
        if r.invalid_count:
            err.print(f"{r.kick}: {r.invalid_count} of {len(r.table)} records rejected by the "
                      "physics guard (kept out of the draws)")
    return out


def _games(infos, records, params, games: int, seed: int, a_players, workers: int,
           err: Console) -> tuple[list, bool]:
    from kicklab.duel import models
    from kicklab.duel.series import play_series

    a, b = infos[0].ref, infos[1].ref
    score = {"a": 0, "b": 0, "w": 0, "t": 0, "l": 0}
    with _progress(err) as progress:
        bar = progress.add_task("", total=games)

        def seen(g) -> None:
            score["a"] += g.goals_a
            score["b"] += g.goals_b
            score["wtl"[1 - (g.difference > 0) + (g.difference < 0)]] += 1
            progress.update(bar, advance=1, description=f"{a} {score['a']} : {score['b']} {b}"
                            f"  (won {score['w']} tied {score['t']} lost {score['l']})")

        return play_series(models(infos, records, params), games, seed, params, a_players,
                           workers, seen)


def _ci(x: dict) -> str:
    lo, hi = x["ci95"]
    return f"{x['mean']:.3f}" + ("" if math.isnan(lo) else f" [{lo:.3f}, {hi:.3f}]")


def _game_table(s: dict, a: str, b: str) -> Table:
    t = s["test"]
    table = Table("", a, b, title=f"kicklab duel: {s['games']} games ({t['pairs']} seed pairs, "
                                  "sides swapped)")
    table.add_row("goals per game [95% CI]", _ci(s["goals_per_game"]["a"]),
                  _ci(s["goals_per_game"]["b"]))
    table.add_row("won / tied / lost", f"{s['won']} / {s['tied']} / {s['lost']}",
                  f"{s['lost']} / {s['tied']} / {s['won']}")
    for label, key in (("kicks per game", "kicks_per_game"), ("shots per game", "shots_per_game"),
                       ("falls per game", "falls_per_game")):
        table.add_row(label, f"{s[key]['a']:.2f}", f"{s[key]['b']:.2f}")
    table.caption = (f"goal difference {_ci(s['goal_difference'])}; {t['name']}: p = "
                     f"{t['p_value']:.3g} (sign test p = {t['sign_test_p']:.3g}) — "
                     + ("significant" if s["significant"] else "not significant")
                     + f" at {s['alpha']:g}")
    return table


def _run_games(infos, records, params, games, seed, a_players, workers, out, err) -> None:
    from kicklab.duel.report import write_games
    from kicklab.duel.stats import summarise

    played, interrupted = _games(infos, records, params, games, seed, a_players, workers, err)
    if not played:
        raise KicklabError("interrupted before the first game: nothing written")
    a, b = infos[0].ref, infos[1].ref
    summary = {"a": a, "b": b, "mode": "game", "seed": seed, "interrupted": interrupted,
               "a_players": a_players if a_players is not None else params.players,
               "params": asdict(params), "records": [r.summary() for r in records],
               **summarise(played)}
    names = write_games(out, played, summary, (a, b))
    Console().print(_game_table(summary, a, b))
    if interrupted:
        err.print(f"[bold yellow]interrupted[/]: {len(played)} of {games} games played")
    Console().print(f"wrote {out}/{', '.join(names)}")


def _run_challenge(infos, records, attempts: int, seed: int, workers: int, out: Path,
                   err: Console) -> None:
    from kicklab.duel import band
    from kicklab.duel.challenge import challenge_summary, run_challenge
    from kicklab.duel.report import write_attempts

    err.print("kick challenge: kicklab kicks do not walk; the robot is placed behind the ball "
              "in the kick's kickable area")
    bands = [band(i) for i in infos]
    with _progress(err) as progress:
        bar = progress.add_task("challenge", total=attempts * len(infos))
        results, interrupted = run_challenge(
            infos, records, [b[1] if b else None for b in bands], attempts, seed, workers,
            lambda done, _r: progress.update(bar, completed=done))
    summary = {"mode": "challenge", "seed": seed, "attempts": attempts,
               "interrupted": interrupted, **challenge_summary(results)}
    names = write_attempts(out, results, summary)
    table = Table("kick", "mean distance to target (m)", "valid", "falls",
                  title=f"kick challenge: {attempts} attempts, lower is better")
    for k in summary["kicks"]:
        table.add_row(str(k["kick"]), f"{k['mean_score_m']:.2f}", str(k["valid"]), str(k["falls"]))
    if "test" in summary:
        table.caption = f"{summary['test']['name']}: p = {summary['test']['p_value']:.3g}"
    Console().print(table)
    Console().print(f"wrote {out}/{', '.join(names)}")


@click.command("duel")
@click.argument("a")
@click.argument("b")
@click.option("--mode", type=click.Choice(("game", "challenge")), default="game",
              show_default=True, help="Team games (modelled) or the kick challenge (physics).")
@click.option("--games", type=int, default=None,
              help=f"Games (default {DEFAULT_GAMES}); each seed is played twice, sides swapped.")
@click.option("--attempts", type=int, default=None,
              help=f"Challenge attempts per kick (default {DEFAULT_ATTEMPTS}, or --games).")
@click.option("--players", type=int, default=11, show_default=True, help="Players per team.")
@click.option("--a-players", type=int, default=None,
              help="Players of team A who use kick A (the others use B's); default all.")
@click.option("--minutes", type=float, default=10.0, show_default=True, help="Game length.")
@seed_option(0, "Seed of the series (games and challenge attempts).")
@click.option("--out", type=click.Path(path_type=Path), help="Output folder "
              "(default duel-A-vs-B).")
@click.option("--force", is_flag=True, help="Write into an existing output folder.")
@click.option("--cache", type=click.Path(path_type=Path), default=None,
              help="Folder of cached kick records (default $XDG_CACHE_HOME/kicklab/records).")
@robot_option("naotoe")
@workers_option()
@trust_option()
def command(a: str, b: str, mode: str, games: int | None, attempts: int | None, players: int,
            a_players: int | None, minutes: float, seed: int, out: Path | None, force: bool,
            cache: Path | None, robot: str, workers: int, trust: bool) -> None:
    """Compare kicks A and B: paired games of two teams that differ only in their kick
    (goals, won/tied/lost, a paired test) or the kick challenge (--mode challenge).

    Kick outcomes, falls and kickable areas are measured in the physics world (once per
    kick file, then cached); walking, strategy and interception are modelled."""
    from kicklab.duel import check_counts, duel_kicks
    from kicklab.duel.params import GameParams

    params = GameParams(players=players, minutes=minutes)
    n = games if mode == "game" else (attempts or games or DEFAULT_ATTEMPTS)
    n = DEFAULT_GAMES if n is None else n
    check_counts(n, a_players, players)
    out_dir = _out_dir(out, a, b, mode, force)
    infos = duel_kicks(a, b, robot, trust)
    err = Console(stderr=True, emoji=False)
    records = _records(infos, cache, workers, err)
    if mode == "challenge":
        return _run_challenge(infos, records, n, seed, workers, out_dir, err)
    _run_games(infos, records, params, n, seed, a_players, workers, out_dir, err)
