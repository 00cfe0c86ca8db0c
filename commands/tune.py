"""``kicklab tune keyframe|reach|aim|curve``: search a kick's parameters, write the kick found."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import click
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from kicklab.commands._cmdline import command_line
from kicklab.commands._options import Numbers, Words, robot_option, workers_option
from kicklab.errors import KicklabError


class _Display:
    """Turns a search's events into a progress bar per stage and a line per generation."""

    def __init__(self, progress: Progress) -> None:
        self.progress, self.bar, self.stage = progress, None, None

    def __call__(self, event) -> None:
        from kicklab.tuning.search import Candidate, Generation, Played

        if isinstance(event, Played):
            if event.stage != self.stage or self.bar is None:
                if self.bar is not None:
                    self.progress.remove_task(self.bar)
                self.bar, self.stage = self.progress.add_task(event.stage, total=event.total), \
                    event.stage
            self.progress.update(self.bar, completed=event.done)
        elif isinstance(event, Generation):
            self.progress.console.print(f"  evaluations {event.evaluations}: generation best "
                                        f"{event.best:.2f}, overall {event.overall:.2f}")
        elif isinstance(event, Candidate):
            self.progress.console.print(f"{event.index:3d} score {event.score:6.2f} "
                                        f"{event.detail}")


@contextmanager
def _display() -> Iterator[_Display]:
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=Console(stderr=True), transient=True) as p:
        yield _Display(p)


def _check_out(out: Path | None, force: bool) -> None:
    if out is not None and out.exists() and not force:
        raise KicklabError(f"{out} exists; pass --force to replace it")


def _write(out: Path, text: str) -> None:
    from kicklab.atomic import write_text

    write_text(out, text)
    Console().print(f"wrote {out}")


def search_options(evals: int, episodes: int, test_episodes: int, sigma: float, seed: int,
                   name: str):
    """--evals, --episodes, --test-episodes, --sigma, --seed, --name, --out and --force."""
    def decorate(f):
        for option in reversed([
                click.option("--evals", type=int, default=evals, show_default=True,
                             help="CMA-ES evaluations in all."),
                click.option("--episodes", type=int, default=episodes, show_default=True,
                             help="Episodes per candidate."),
                click.option("--test-episodes", type=int, default=test_episodes,
                             show_default=True, help="Held-out episodes for before and after."),
                click.option("--sigma", type=float, default=sigma, show_default=True,
                             help="CMA-ES initial step size."),
                click.option("--seed", type=int, default=seed, show_default=True,
                             help="CMA-ES seed."),
                click.option("--name", default=name, show_default=True,
                             help="The written kick's name."),
                click.option("--out", type=click.Path(path_type=Path), default=None,
                             help="Write the kick file here."),
                click.option("--force", is_flag=True, help="Replace an existing --out file.")]):
            f = option(f)
        return f
    return decorate


@click.group("tune")
def command() -> None:
    """Search a kick's parameters (keyframe angles, reach gains, aim tables, distance
    curves) and write the kick found."""


# --- keyframe --------------------------------------------------------------------------------
@command.command("keyframe")
@robot_option()
@click.option("--evals", type=int, default=240, show_default=True,
              help="CMA-ES evaluations in all.")
@click.option("--episodes", type=int, default=8, show_default=True,
              help="Episodes (seeds 0..N-1) per candidate and substep count.")
@click.option("--substeps", type=Numbers(integer=True), default="1,2", show_default=True,
              help="Physics substep counts every candidate plays at.")
@click.option("--seed", type=int, default=7, show_default=True, help="CMA-ES seed.")
@click.option("--out", type=click.Path(path_type=Path), default=Path("keyframe-tuned.toml"),
              show_default=True, help="The keyframe file (rewritten at every new best).")
@click.option("--force", is_flag=True, help="Replace an existing --out file.")
@click.option("--start", type=click.Path(path_type=Path), default=None,
              help="A keyframe file written by this search to start from.")
@click.option("--sigma", type=float, default=0.15, show_default=True,
              help="CMA-ES initial step size.")
@click.option("--name", default=None, help="The kick's name (default keyframe, keyframe-nao).")
@click.option("--reach", is_flag=True, help="Also search a support-toe bend and a swing lean.")
@click.option("--adapt", is_flag=True, help="Also search reach gains (the swing and the lean "
              "follow the ball's distance at the trigger).")
@click.option("--only-adapt", is_flag=True,
              help="Search only the --adapt gains; every other value stays --start's.")
@click.option("--objective", type=click.Choice(("kick", "distance")), default="kick",
              show_default=True, help="kick: long kicks that stay up; distance: ball distance "
              "alone, falls allowed.")
@click.option("--good-bonus", type=float, default=2.0, show_default=True,
              help="Score added per kick of >= 2.2 m that stays up.")
@workers_option(2)
def keyframe(robot, evals, episodes, substeps, seed, out, force, start, sigma, name, reach,
             adapt, only_adapt, objective, good_bonus, workers) -> None:
    """Tune the hand-designed keyframe kick's angles and phase lengths with CMA-ES."""
    from kicklab.tuning.keyframe import KeyframeSearch, check_search, to_toml, tune_keyframe

    search = KeyframeSearch(robot, evals, episodes, tuple(substeps), seed, sigma,
                            None if start is None else str(start), reach, adapt, only_adapt,
                            objective, good_bonus, workers)
    check_search(search)
    _check_out(out, force)
    made_by = command_line()

    def on_best(cand, index, score) -> None:
        from kicklab.atomic import write_text

        write_text(out, to_toml(cand, f"{made_by} (evaluation {index}, score {score.value:.2f})",
                                robot, name))

    with _display() as display:
        _, best = tune_keyframe(search, on_best, display)
    Console().print(f"best score {best.value:.2f} ({best.detail()}); wrote {out}")


# --- reach -----------------------------------------------------------------------------------
@command.command("reach")
@click.option("--kick", default=None, help="The straight kick (default: the bundled ppo's own "
              "first stage, trained/ppo-straight-1/kicks/update-01565.kick).")
@click.option("--ref", type=float, default=0.225, show_default=True,
              help="m ahead of the torso where the ramp starts.")
@click.option("--span", type=float, default=0.05, show_default=True,
              help="m over which the ramp reaches 1.")
@search_options(evals=150, episodes=40, test_episodes=60, sigma=0.08, seed=3, name="ppo-reach")
@workers_option(2)
def reach(kick, ref, span, evals, episodes, test_episodes, sigma, seed, name, out, force,
          workers) -> None:
    """Find a reach correction for a straight kick by CMA-ES on the far starts it misses."""
    from kicklab.tuning.reach import DEFAULT_KICK, ReachSearch, check_search, reach_toml, tune_reach
    from kicklab.tuning.search import base_ref

    search = ReachSearch(kick or DEFAULT_KICK, ref, span, evals, episodes, test_episodes,
                         sigma, seed, name, workers)
    check_search(search)
    _check_out(out, force)
    made_by = command_line()
    with _display() as display:
        result = tune_reach(search, display)
    table = Table("kick", "tuning starts", "test starts", title="reach: far starts")
    table.add_row(f"base {search.kick}", str(result.before[0]), str(result.before[1]))
    table.add_row("with the best gains", str(result.after[0]), str(result.after[1]))
    console = Console()
    console.print(table)
    console.print("gains: " + ", ".join(f"{e} {g:+.3f}" for e, g in result.gains.items()))
    if out is not None:
        _write(out, reach_toml(name, base_ref(search.kick, out.parent), ref, span,
                               result.gains, made_by))


# --- aim -------------------------------------------------------------------------------------
def _fit_cells(fit) -> list[str]:
    return [f"{fit.reward_mean:.2f}", f"{fit.falls_per_100:.1f}%", f"{fit.direction_slope:.2f}",
            f"{fit.distance_slope:.2f}", f"{fit.direction_error_deg:.1f} deg"]


def _fit_table(title: str, rows) -> Table:
    table = Table("kick", "seeds", "reward", "falls", "direction slope", "distance slope",
                  "direction error", title=title)
    for label, seeds, fit in rows:
        table.add_row(label, seeds, *_fit_cells(fit))
    return table


@command.command("aim")
@click.option("--kick", default=None, help="The straight kick to aim (default: "
              "trained/ppo-straight-2/kicks/update-00742.kick).")
@click.option("--start", default=None, help="An aim kick file to start from (its base is the "
              "kick; its gains are kept for the entries not tuned).")
@click.option("--tables", type=Words(), default="aim_left,aim_right,shorten", show_default=True,
              help="The aim tables to tune.")
@click.option("--legs", type=click.Choice(("right", "left", "both")), default="both",
              show_default=True, help="Whose leg joints get gains.")
@click.option("--entries", type=click.Choice(("angle", "speed", "both")), default="angle",
              show_default=True, help="Angle and/or max-speed entries.")
@click.option("--keys", type=Words(), default=None,
              help="Tune only these gain keys per table (e.g. rle2,lle2,rle4_speed,rle2@4-8), "
                   "instead of --legs/--entries.")
@click.option("--distances", type=Numbers(), default="3,10", show_default=True,
              help="LO,HI: shorten applies in full at LO m, not at all from HI m.")
@search_options(evals=600, episodes=40, test_episodes=300, sigma=0.05, seed=1, name="ppo-aim")
@workers_option(2)
def aim(kick, start, tables, legs, entries, keys, distances, evals, episodes, test_episodes,
        sigma, seed, name, out, force, workers) -> None:
    """Find aim offsets for a straight kick by CMA-ES on the multi-directional reward."""
    from kicklab.tuning.aim import DEFAULT_KICK, AimSearch, aim_toml, check_search, tune_aim
    from kicklab.tuning.search import base_ref

    if len(distances) != 2:
        raise KicklabError("--distances takes LO,HI (two numbers)")
    search = AimSearch(kick or DEFAULT_KICK, start, tuple(tables), legs, entries,
                       tuple(keys or ()), tuple(distances), evals, episodes, test_episodes,
                       sigma, seed, name, workers)
    check_search(search)
    _check_out(out, force)
    made_by = command_line()
    with _display() as display:
        r = tune_aim(search, display)
    console = Console()
    console.print(_fit_table(f"aim: {r.kick}{' + ' + start if start else ''}, {r.gains} gains",
                             [("start", "tuning (-45..45 deg)", r.start_tune),
                              ("start", "test (-30..30 deg)", r.start_test),
                              ("best candidate", "test (-30..30 deg)", r.best_test),
                              ("CMA-ES mean", "test (-30..30 deg)", r.mean_test)]))
    console.print(f"kept the {r.kept}")
    for t in ("aim_left", "aim_right", "shorten"):
        gains = getattr(r.aim, t)
        if gains:
            console.print(f"{t}: " + ", ".join(f"{e} {g:+.3f}" for e, g in gains.items()))
    if out is not None:
        _write(out, aim_toml(name, base_ref(r.kick, out.parent), r.aim, made_by))


# --- curve -----------------------------------------------------------------------------------
@command.command("curve")
@click.option("--start", required=True, help="The aim kick file whose curves to choose.")
@click.option("--grid", type=Numbers(), default="3,3.5,4,4.5,5,5.5,6,6.5,7,7.5,8,8.5,9,9.5",
              show_default=True, help="Desired distances to choose at, m.")
@click.option("--shares", type=Numbers(), default="0,0.125,0.25,0.375,0.5,0.625,0.75,0.875,1",
              show_default=True, help="Shorten shares to try at each distance.")
@click.option("--episodes", type=int, default=60, show_default=True,
              help="Episodes per candidate and distance.")
@click.option("--test-episodes", type=int, default=300, show_default=True,
              help="Held-out episodes for before and after.")
@click.option("--name", default="ppo-aim-curve", show_default=True,
              help="The written kick's name.")
@click.option("--out", type=click.Path(path_type=Path), default=None,
              help="Write the kick file here.")
@click.option("--force", is_flag=True, help="Replace an existing --out file.")
@workers_option(2)
def curve(start, grid, shares, episodes, test_episodes, name, out, force, workers) -> None:
    """Choose an aim kick's distance curves by a grid search, one desired distance at a time."""
    from kicklab.tuning.aim import aim_toml
    from kicklab.tuning.curve import CurveSearch, check_search, tune_curve
    from kicklab.tuning.search import base_ref

    search = CurveSearch(start, tuple(grid), tuple(shares), episodes, test_episodes, name,
                         workers)
    check_search(search)
    _check_out(out, force)
    made_by = command_line()
    with _display() as display:
        r = tune_curve(search, display)
    table = Table("distance", "shorten share", "residual", "reward", "falls", "kicked",
                  "direction error", title=f"curve: choices on {episodes} tuning seeds")
    for c in r.choices:
        table.add_row(f"{c.distance:4.1f} m", f"{c.share:.3f}", str(c.residual),
                      f"{c.reward:.2f}", f"{c.falls_per_100:.1f}%",
                      f"{c.kicked_mean:.2f} m (sd {c.kicked_sd:.2f})",
                      f"{c.direction_error_deg:.1f} deg")
    console = Console()
    console.print(table)
    console.print(_fit_table("curve: test seeds (-30..30 deg, 3..10 m)",
                             [("start", "test", r.start_test), ("result", "test", r.result_test)]))
    if out is not None:
        _write(out, aim_toml(name, base_ref(r.base, out.parent), r.aim, made_by,
                             "kicklab tune curve"))
