"""``kicklab area``: the kickable-area map of a kick over torso starts around the ball."""

from __future__ import annotations

from pathlib import Path

import click
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from kicklab.area import (
    DEFAULT_KICKS_PER_CELL,
    DEFAULT_THRESHOLD,
    DEFAULT_X,
    DEFAULT_Y,
    AreaGrid,
    default_y,
    parse_threshold,
)
from kicklab.commands._options import robot_option, trust_option, workers_option
from kicklab.errors import KicklabError


def _kick_ref(kick: str | None, policy: str | None) -> str:
    if kick is not None and policy is not None:
        raise KicklabError("give the kick as KICK or as --policy, not both")
    if kick is None and policy is None:
        raise KicklabError("give a kick: KICK (a bundled name or a kick file) or --policy FILE")
    return kick if kick is not None else policy


def _out_dir(out: Path | None, ref: str, force: bool) -> Path:
    out = out if out is not None else Path(f"area-{Path(ref).stem}")
    if out.exists() and not force:
        raise KicklabError(f"output folder {str(out)!r} exists; pass --force to write into it")
    if out.exists() and not out.is_dir():
        raise KicklabError(f"output {str(out)!r} is a file, not a folder")
    return out


def _infos(ref: str, other: str | None, robot: str | None, trust: bool) -> list:
    from kicklab.evaluation import kick_info

    first = kick_info(ref, robot, trust)
    infos = [first]
    if other is not None:
        second = kick_info(other, first.robot, trust)
        if getattr(second, "leg", "right") != getattr(first, "leg", "right"):
            raise KicklabError(f"{ref!r} and {other!r} kick with different legs: their maps "
                               "are mirror images; compare kicks of one leg")
        infos.append(second)
    return infos


def _play(infos, grid: AreaGrid, workers: int) -> list:
    from kicklab.area import run_area
    from kicklab.evaluation import EngineSettings

    maps = []
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=Console(stderr=True), transient=True) as progress:
        for info in infos:
            bar = progress.add_task(f"{info.ref}", total=grid.kicks)
            amap = run_area(info, grid, EngineSettings(workers=workers),
                            lambda done, _r, bar=bar: progress.update(bar, completed=done))
            if amap.interrupted:
                raise KicklabError("interrupted: nothing written")
            maps.append(amap)
    return maps


def _write(out: Path, maps, reward: float, threshold) -> None:
    import json

    from kicklab import atomic
    from kicklab.area import summary, write_cells
    from kicklab.areaplots import area_figure, vs_figure

    out.mkdir(parents=True, exist_ok=True)
    pairs = [(m, reward) for m in maps]
    write_cells(out / "cells.csv", pairs)
    atomic.write_text(out / "summary.json", json.dumps(summary(pairs, threshold), indent=2) + "\n")
    atomic.write_with(out / "area.png", lambda tmp: area_figure(maps[0], reward, tmp))
    if len(maps) > 1:
        atomic.write_with(out / "area-vs.png", lambda tmp: vs_figure(maps[0], maps[1], reward, tmp))


def _table(maps, reward: float, grid: AreaGrid) -> Table:
    n = grid.per_cell
    table = Table(title=f"kickable area (mean reward >= {reward:.3g}; cell "
                        f"{grid.cell_area_cm2:g} cm², {n} kick{'s' if n > 1 else ''} per cell)")
    table.add_column("kick", no_wrap=True)
    for name in ("best cell reward", "cells passing", "area cm²", "in training rect cm²",
                 "falls /100"):
        table.add_column(name, justify="right")
    for m in maps:
        s = m.summary(reward)
        table.add_row(m.kick.ref, f"{s['best_cell']['reward_mean']:.3f}",
                      f"{s['cells_passing']}/{len(m.cells)}", f"{s['area_cm2']:.1f}",
                      f"{s['area_in_training_cm2']:.1f} ({100 * s['training_share']:.0f}%)",
                      f"{s['falls_per_100']:.1f}")
    return table


@click.command("area")
@click.argument("kick", required=False)
@click.option("--policy", help="The kick file (the same as KICK; give one or the other).")
@click.option("--kicks-per-cell", type=int, default=DEFAULT_KICKS_PER_CELL, show_default=True,
              help="Kicks per grid cell (1: from the cell's centre; more: from points drawn "
                   "within the cell).")
@click.option("--x", "x_range", default=DEFAULT_X, show_default=True, metavar="A:B:STEP",
              help="Torso start x relative to the ball, m (- = behind): cell centres A..B.")
@click.option("--y", "y_range", metavar="A:B:STEP",
              help=f"Torso start y relative to the ball, m (+ = left): cell centres A..B "
                   f"[default: {DEFAULT_Y}; mirrored for a left-leg kick].")
@click.option("--vs", "other", help="A second kick: both maps and outlines in area-vs.png.")
@click.option("--threshold", default=DEFAULT_THRESHOLD, show_default=True,
              help="A cell passes when its mean reward reaches this: a reward (e.g. 3.5) or "
                   "P% of KICK's best cell mean reward (the same reward for --vs).")
@click.option("--out", type=click.Path(path_type=Path),
              help="Output folder (default: area-<kick>).")
@click.option("--force", is_flag=True, help="Write into an existing output folder.")
@robot_option(default=None)
@workers_option()
@trust_option()
def command(kick: str | None, policy: str | None, kicks_per_cell: int, x_range: str,
            y_range: str | None, other: str | None, threshold: str, out: Path | None, force: bool,
            robot: str | None, workers: int, trust: bool) -> None:
    """Map KICK's kickable area: play it from a grid of torso starts around the ball and
    write cells.csv, summary.json and area.png (area-vs.png with --vs) into --out.

    The default grid is 11 x 9 cells of 2.5 cm (the training rectangle x -28..-15 cm,
    y 0.5..10.5 cm and a cell or more around it); at 4 kicks per cell that is 396 kicks per
    kick, about 1.5 min of CPU (two workers: about a minute on an idle machine)."""
    ref = _kick_ref(kick, policy)
    AreaGrid.parse(x_range, y_range or DEFAULT_Y, kicks_per_cell)  # bad input: before any work
    level = parse_threshold(threshold)
    out_dir = _out_dir(out, ref, force)
    infos = _infos(ref, other, robot, trust)
    leg = getattr(infos[0], "leg", "right")
    grid = AreaGrid.parse(x_range, y_range or default_y(leg), kicks_per_cell)
    maps = _play(infos, grid, workers)
    reward = level.resolve(maps[0].best().reward_mean)
    _write(out_dir, maps, reward, level)
    console = Console()
    console.print(_table(maps, reward, grid))
    console.print(f"wrote {out_dir}/cells.csv, summary.json, area.png"
                  + (", area-vs.png" if len(maps) > 1 else ""))
