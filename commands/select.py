"""``kicklab select``: pick a run's kick among its checkpoint kicks, on monitoring seeds."""

from __future__ import annotations

from pathlib import Path

import click
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Column, Table

from kicklab.commands._options import seed_option, workers_option

MONITOR_KICKS = 300


def _table(checkpoints, first_seed: int, n: int, best: int | None) -> Table:
    width = max((len(c.path.name) for c in checkpoints), default=4)
    table = Table(Column("kick", no_wrap=True, min_width=width), "update", "hours", "distance",
                  "median", "p10", "falls",
                  "under 5 m", "reward",
                  title=f"{len(checkpoints)} checkpoint kicks, monitoring seeds "
                        f"{first_seed:,}..{first_seed + n - 1:,}")
    for i, c in enumerate(checkpoints):
        s = c.summary
        style = "bold green" if i == best else None
        table.add_row(c.path.name, str(c.update), f"{c.hours:.2f}", f"{s.distance_mean:.2f} m",
                      f"{s.distance_median:.2f}", f"{s.distance_p10:.2f}",
                      f"{s.falls_per_100:.1f}%", f"{s.under5_per_100:.1f}%",
                      f"{s.reward_mean:.2f}", style=style)
    return table


@click.command("select")
@click.argument("run", type=click.Path(path_type=Path))
@click.option("--last", type=click.IntRange(min=0), default=0, show_default=True,
              help="Only the last N kept checkpoint kicks (0: all).")
@click.option("--kicks", type=click.IntRange(min=1), default=MONITOR_KICKS, show_default=True,
              help="Monitoring episodes per checkpoint kick.")
@seed_option(0, "Offset of the first seed in the monitoring band (seeds 800,000,000 + S on).")
@click.option("--max-falls", type=click.FloatRange(min=0.0), default=None,
              help="Falls bound of the pick, % (default: the task's target, 7 straight, "
                   "10 multi-directional).")
@workers_option(2)
def command(run: Path, last: int, kicks: int, seed: int, max_falls: float | None,
            workers: int) -> None:
    """Play each checkpoint kick of RUN (RUN/kicks/update-*.kick) on the same monitoring
    seeds and pick the highest mean reward within the falls bound."""
    from kicklab.evaluation import MONITOR_SEED
    from kicklab.select import (
        checkpoint_kicks,
        default_max_falls,
        pick,
        run_kick_info,
        score_checkpoints,
    )

    paths = checkpoint_kicks(run, last)
    bound = max_falls if max_falls is not None else default_max_falls(
        run_kick_info(paths[-1:])[0].task)
    first = MONITOR_SEED + seed
    console = Console()
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), TextColumn("[dim]Ctrl-C keeps what was played"),
                  console=Console(stderr=True), transient=True) as progress:
        bar = progress.add_task(f"{len(paths)} kicks of {run}", total=len(paths) * kicks)
        checkpoints, interrupted = score_checkpoints(
            paths, kicks, first, workers, lambda done, _r: progress.update(bar, completed=done))
    best = pick([c.summary for c in checkpoints], bound)
    console.print(_table(checkpoints, first, kicks, best))
    if interrupted:
        console.print(f"[bold yellow]interrupted[/]: {len(checkpoints)} of {len(paths)} kicks "
                      "played in full")
    if best is None:
        console.print(f"no kick within {bound:g}% falls")
    else:
        console.print(f"pick: {checkpoints[best].path} (highest mean reward with falls <= "
                      f"{bound:g}%)")
